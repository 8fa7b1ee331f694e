//! Clipping in plotting coordinates to the plotting area's rectangle:
//! polylines (Liang–Barsky per segment) and polygons (Sutherland–Hodgman).
//! Plotters clamps out-of-range points onto the border instead, which would
//! distort lines and bands.

/// A rectangle in plotting coordinates: (x_lo, x_hi, y_lo, y_hi).
pub(super) type Rect = (f64, f64, f64, f64);

/// Whether a point lies in the rectangle (its edges included).
pub(super) fn contains(r: Rect, q: (f64, f64)) -> bool {
    q.0 >= r.0 && q.0 <= r.1 && q.1 >= r.2 && q.1 <= r.3
}

/// Clip a polyline (axis coordinates, None breaks it) to a rectangle
/// (Liang–Barsky per segment); returns the visible pieces.
pub(super) fn clip_polyline(points: &[Option<(f64, f64)>], r: Rect) -> Vec<Vec<(f64, f64)>> {
    let (x0, x1, y0, y1) = r;
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let inside = |p: (f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
    let flush = |cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    if points.len() == 1 {
        return Vec::new();
    }
    for w in points.windows(2) {
        let (Some(a), Some(b)) = (w[0], w[1]) else {
            flush(&mut cur, &mut out);
            continue;
        };
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - x0),
            (dx, x1 - a.0),
            (-dy, a.1 - y0),
            (dy, y1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                    break;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if !visible || t0 > t1 {
            flush(&mut cur, &mut out);
            continue;
        }
        let pa = (a.0 + t0 * dx, a.1 + t0 * dy);
        let pb = (a.0 + t1 * dx, a.1 + t1 * dy);
        if cur.is_empty() || t0 > 0.0 || !inside(a) {
            flush(&mut cur, &mut out);
            cur.push(pa);
        }
        cur.push(pb);
        if t1 < 1.0 {
            flush(&mut cur, &mut out);
        }
    }
    flush(&mut cur, &mut out);
    out
}

/// Clip a polygon to a rectangle (Sutherland–Hodgman).
pub(super) fn clip_polygon(poly: &[(f64, f64)], r: Rect) -> Vec<(f64, f64)> {
    let (x0, x1, y0, y1) = r;
    let mut pts = poly.to_vec();
    type Edge = (
        fn((f64, f64), f64) -> bool,
        fn((f64, f64), (f64, f64), f64) -> (f64, f64),
        f64,
    );
    let ix = |a: (f64, f64), b: (f64, f64), x: f64| {
        let t = (x - a.0) / (b.0 - a.0);
        (x, a.1 + t * (b.1 - a.1))
    };
    let iy = |a: (f64, f64), b: (f64, f64), y: f64| {
        let t = (y - a.1) / (b.1 - a.1);
        (a.0 + t * (b.0 - a.0), y)
    };
    let edges: [Edge; 4] = [
        (|p, v| p.0 >= v, ix, x0),
        (|p, v| p.0 <= v, ix, x1),
        (|p, v| p.1 >= v, iy, y0),
        (|p, v| p.1 <= v, iy, y1),
    ];
    for (inside, cut, v) in edges {
        if pts.is_empty() {
            break;
        }
        let input = std::mem::take(&mut pts);
        let mut prev = *input.last().unwrap_or(&(0.0, 0.0));
        for &p in &input {
            if inside(p, v) {
                if !inside(prev, v) {
                    pts.push(cut(prev, p, v));
                }
                pts.push(p);
            } else if inside(prev, v) {
                pts.push(cut(prev, p, v));
            }
            prev = p;
        }
    }
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_inside() {
        let r = (0.0, 1.0, 0.0, 1.0);
        let line = [Some((-1.0, 0.5)), Some((0.5, 0.5)), Some((2.0, 0.5))];
        let pieces = clip_polyline(&line, r);
        assert_eq!(pieces, vec![vec![(0.0, 0.5), (0.5, 0.5), (1.0, 0.5)]]);
        let out = [Some((0.5, 0.5)), Some((0.5, 3.0)), Some((0.6, 0.5))];
        let pieces = clip_polyline(&out, r);
        assert_eq!(pieces.len(), 2);
        let poly = clip_polygon(&[(-1.0, -1.0), (2.0, -1.0), (2.0, 2.0), (-1.0, 2.0)], r);
        assert_eq!(poly.len(), 4);
    }
}
