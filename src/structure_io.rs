//! Initial structures in and out (issue 17): the LAMMPS data file
//! (`atom_style sphere`, SI units) and the CSV (nm, with the cell side) that
//! `sweep structure` writes, and the reader that `simulate --init` and a
//! spec's `protocol.initial_structure: {"file": …}` use.
//!
//! **Exact round trip.** A coordinate is written as the decimal digits of
//! its reduced value (the shortest that read back to the same double) with
//! the decimal exponent shifted by that of the diameter, when the diameter
//! is a power of ten in the file's unit (10 nm = 1e-8 m = 1e1 nm, the
//! default): x = 1.2345 d is written `1.2345e-8` (m), an exact decimal
//! scaling, and read back by shifting the exponent again, which gives the
//! same double. Any other diameter is multiplied and divided in binary
//! (within an ulp). So `sweep structure` → import gives bit-identical
//! positions, and the job from an imported file the same trajectory as the
//! job that grew it.
//!
//! **Checks** (each error names the file and the line): the box is square
//! and its z extent holds the plane; every particle lies inside the cell and
//! at z = 0; every diameter is the model's and every density the
//! material's; ids are 1..N, each once; N is the job's. Overlapping pairs are
//! reported (count and deepest overlap); beyond [`MAX_INITIAL_OVERLAP_D`] the
//! file is refused.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::engine::neighbor::nearest_image;
use crate::engine::params::{JobParams, StructureFile};
use crate::engine::schedule;
use crate::engine::units::Units;
use crate::engine::Structure;

/// Deepest overlap an imported structure may have, in units of d. The
/// study's tree has its neighbours at the equilibrium overlap (about 1e-3 d);
/// a packing a quarter of the way to the instability limit (0.25 d) is not
/// an initial state but a compressed one, whose stored elastic energy would
/// dominate the first steps.
pub const MAX_INITIAL_OVERLAP_D: f64 = 0.05;

/// The two file formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// LAMMPS data file, `atom_style sphere`, SI units, z = 0.
    Lammps,
    /// CSV: `# side_nm = …` then `x_nm,y_nm`.
    Csv,
}

impl Format {
    /// From the file's whole header, not its first character: a LAMMPS data
    /// file's first line is a title of free text (it may begin with `#`, or
    /// read `x_nm,y_nm`), so the format is LAMMPS when a later line holds
    /// what only its header holds (comments stripped): `N atoms`, the
    /// `xlo xhi` box line, or the `Atoms` section keyword. Else CSV when its
    /// first line that is not a comment is the `x_nm,y_nm` header or a
    /// `# side_nm =` line is there; anything else is read as LAMMPS, whose
    /// errors then say what its header lacks.
    fn sniff(text: &str) -> Format {
        let lammps_line = |line: &str| {
            let words: Vec<&str> = content(line).split_whitespace().collect();
            matches!(
                words.as_slice(),
                [_, "atoms"] | [_, _, "xlo", "xhi"] | ["Atoms"]
            )
        };
        if text.lines().skip(1).any(lammps_line) {
            return Format::Lammps;
        }
        let csv_header = text
            .lines()
            .map(content)
            .find(|c| !c.is_empty())
            .is_some_and(|c| c.starts_with("x_nm"));
        let side_comment = text.lines().any(|l| {
            l.trim_start()
                .strip_prefix('#')
                .and_then(|c| c.split_once('='))
                .is_some_and(|(key, _)| key.trim() == "side_nm")
        });
        if csv_header || side_comment {
            Format::Csv
        } else {
            Format::Lammps
        }
    }
}

/// A structure read from a file, with what the checks found.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub structure: Structure,
    /// BLAKE3 of the file's bytes, hex.
    pub blake3: String,
    pub format: Format,
    /// Pairs closer than one diameter, and the deepest overlap (units of d).
    pub overlapping_pairs: usize,
    pub max_overlap_d: f64,
}

/// Why a file was refused: the file, the line (0: the file as a whole) and
/// what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", file.display(), if *line > 0 { format!(":{line}") } else { String::new() })]
pub struct ImportError {
    pub file: PathBuf,
    pub line: usize,
    pub message: String,
}

/// The decimal exponent k with d = 10^k (in the unit `unit_m`), if any.
fn power_of_ten(d_m: f64, unit_m: f64) -> Option<i32> {
    let d = d_m / unit_m;
    let k = d.log10().round() as i32;
    (format!("{d:e}") == format!("1e{k}")).then_some(k)
}

/// `x · 10^k` as decimal text: the shortest digits of x, exponent shifted.
fn shifted(x: f64, k: i32) -> String {
    let s = format!("{x:e}");
    let (mantissa, exp) = s.split_once('e').expect("{:e} has an exponent");
    let exp: i32 = exp.parse().expect("{:e} exponent is an integer");
    format!("{mantissa}e{}", exp + k)
}

/// The number a token writes divided by 10^k, correctly rounded.
fn unshifted(token: &str, k: i32) -> Option<f64> {
    let (mantissa, exp) = match token.find(['e', 'E']) {
        Some(at) => (&token[..at], token[at + 1..].parse::<i32>().ok()?),
        None => (token, 0),
    };
    let v: f64 = format!("{mantissa}e{}", exp - k).parse().ok()?;
    // Reject what f64 parsing accepts but a number column should not ("inf").
    v.is_finite().then_some(v)
}

/// Conversion of lengths between a file's unit and the reduced unit d.
struct Scale {
    /// d in the file's unit.
    d: f64,
    /// d = 10^k in the file's unit.
    power: Option<i32>,
}

impl Scale {
    fn new(d_m: f64, unit_m: f64) -> Self {
        Scale {
            d: d_m / unit_m,
            power: power_of_ten(d_m, unit_m),
        }
    }

    fn write(&self, x: f64) -> String {
        match self.power {
            Some(k) => shifted(x, k),
            None => format!("{:e}", x * self.d),
        }
    }

    fn read(&self, token: &str) -> Option<f64> {
        match self.power {
            Some(k) => unshifted(token, k),
            None => token
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(|v| v / self.d),
        }
    }
}

/// Write a structure (reduced units) as a LAMMPS data file; `title` is the
/// first line's text.
pub fn write_lammps_data(
    w: &mut dyn Write,
    job: &JobParams,
    x: &[f64],
    y: &[f64],
    side: f64,
    title: &str,
) -> std::io::Result<()> {
    let units = Units::of(&job.model.material);
    let d = units.length_m;
    let m = Scale::new(d, 1.0);
    writeln!(w, "LAMMPS data file: {title} (SI units)")?;
    writeln!(w)?;
    writeln!(w, "{} atoms", x.len())?;
    writeln!(w, "1 atom types")?;
    writeln!(w)?;
    writeln!(w, "0 {} xlo xhi", m.write(side))?;
    writeln!(w, "0 {} ylo yhi", m.write(side))?;
    writeln!(w, "{} {} zlo zhi", m.write(-0.5), m.write(0.5))?;
    writeln!(w)?;
    writeln!(w, "Atoms # sphere")?;
    writeln!(w)?;
    for k in 0..x.len() {
        // id type diameter density x y z
        writeln!(
            w,
            "{} 1 {:e} {:e} {} {} 0",
            k + 1,
            d,
            job.model.material.density_kg_m3,
            m.write(x[k]),
            m.write(y[k])
        )?;
    }
    Ok(())
}

/// Write a structure (reduced units) as CSV in nm, the cell side first.
pub fn write_csv(
    w: &mut dyn Write,
    job: &JobParams,
    x: &[f64],
    y: &[f64],
    side: f64,
    title: &str,
) -> std::io::Result<()> {
    let units = Units::of(&job.model.material);
    let nm = Scale::new(units.length_m, 1e-9);
    writeln!(w, "# {title}")?;
    writeln!(w, "# side_nm = {}", nm.write(side))?;
    writeln!(w, "x_nm,y_nm")?;
    for k in 0..x.len() {
        writeln!(w, "{},{}", nm.write(x[k]), nm.write(y[k]))?;
    }
    Ok(())
}

/// What the readers collect before the checks common to both formats.
struct Parsed {
    x: Vec<f64>,
    y: Vec<f64>,
    side: f64,
    /// Line of each particle, for the messages.
    lines: Vec<usize>,
}

/// Read, check and hash `file` as an initial structure of `job`'s material,
/// with `particles` particles when given.
pub fn read(file: &Path, job: &JobParams, particles: Option<usize>) -> Result<Loaded, ImportError> {
    let err = |line: usize, message: String| ImportError {
        file: file.to_path_buf(),
        line,
        message,
    };
    let bytes = std::fs::read(file).map_err(|e| err(0, format!("cannot read it: {e}")))?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        err(
            0,
            format!("not UTF-8 text ({e}): expected a LAMMPS data file or a CSV"),
        )
    })?;
    let format = Format::sniff(text);
    let parsed = match format {
        Format::Lammps => parse_lammps(text, job, &err)?,
        Format::Csv => parse_csv(text, job, &err)?,
    };
    let n = parsed.x.len();
    if let Some(want) = particles.filter(|&want| want != n) {
        return Err(err(
            0,
            format!("it holds {n} particles, the job has {want} (particles)"),
        ));
    }
    for k in 0..n {
        for (v, axis) in [(parsed.x[k], "x"), (parsed.y[k], "y")] {
            if !(0.0..parsed.side).contains(&v) {
                return Err(err(
                    parsed.lines[k],
                    format!(
                        "particle {} is outside the cell: {axis} = {:.6} d, the cell is [0, {:.6}) d",
                        k + 1,
                        v,
                        parsed.side
                    ),
                ));
            }
        }
    }
    let (overlapping_pairs, max_overlap_d, deepest) = overlaps(&parsed.x, &parsed.y, parsed.side);
    if max_overlap_d > MAX_INITIAL_OVERLAP_D {
        let (i, j) = deepest;
        return Err(err(
            parsed.lines[j],
            format!(
                "particles {} and {} overlap by {:.4} d (line {} and this); an initial structure may overlap by at most {MAX_INITIAL_OVERLAP_D} d ({overlapping_pairs} overlapping pair(s) in all)",
                i + 1,
                j + 1,
                max_overlap_d,
                parsed.lines[i]
            ),
        ));
    }
    Ok(Loaded {
        structure: Structure::at_rest(parsed.x, parsed.y, parsed.side),
        blake3: blake3::hash(&bytes).to_hex().to_string(),
        format,
        overlapping_pairs,
        max_overlap_d,
    })
}

/// Read the file of `job`'s `protocol.initial_structure: {"file": …}` (with
/// `{seed}` replaced by the job's seed) into the job. Returns what was read.
pub fn load(job: &mut JobParams) -> Result<Option<Loaded>, ImportError> {
    let crate::engine::params::InitialStructure::File(f) = &job.protocol.initial_structure else {
        return Ok(None);
    };
    let path = f.path.replace("{seed}", &job.seed.to_string());
    let loaded = read(Path::new(&path), job, Some(job.particles))?;
    attach(job, path, &loaded);
    Ok(Some(loaded))
}

/// Make `loaded` (read from `path`) the job's initial structure: its N, its
/// hash and positions, and the initial density its cell gives.
pub fn attach(job: &mut JobParams, path: String, loaded: &Loaded) {
    job.particles = loaded.structure.x.len();
    job.protocol.initial_density = schedule::density_of(job.particles, loaded.structure.side);
    job.protocol.initial_structure = crate::engine::params::InitialStructure::File(StructureFile {
        path,
        blake3: loaded.blake3.clone(),
        loaded: Some(std::sync::Arc::new(loaded.structure.clone())),
    });
}

type ErrFn<'a> = &'a dyn Fn(usize, String) -> ImportError;

/// Checks of one particle's diameter and density columns (SI).
fn check_material(
    job: &JobParams,
    line: usize,
    diameter_m: f64,
    density: Option<f64>,
    err: ErrFn,
) -> Result<(), ImportError> {
    let d = Units::of(&job.model.material).length_m;
    if (diameter_m - d).abs() > 1e-9 * d {
        return Err(err(
            line,
            format!("diameter {diameter_m:e} m; the model's particles have d = {d:e} m (model.material.diameter_nm)"),
        ));
    }
    if let Some(rho) = density {
        let want = job.model.material.density_kg_m3;
        if (rho - want).abs() > 1e-9 * want {
            return Err(err(
                line,
                format!("density {rho} kg/m^3; the model's material has {want} (model.material.density_kg_m3)"),
            ));
        }
    }
    Ok(())
}

/// Content of a LAMMPS data file line: without its comment, trimmed.
fn content(line: &str) -> &str {
    line.split('#').next().unwrap_or("").trim()
}

/// A number column.
fn number(err: ErrFn, line: usize, token: &str, what: &str) -> Result<f64, ImportError> {
    token
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| err(line, format!("{what}: expected a number, got {token:?}")))
}

/// A length column in m, in units of d.
fn length(m: &Scale, err: ErrFn, line: usize, token: &str, what: &str) -> Result<f64, ImportError> {
    m.read(token)
        .ok_or_else(|| err(line, format!("{what}: expected a number, got {token:?}")))
}

/// A LAMMPS data file's header: the atom count and the square cell.
struct LammpsHeader {
    atoms: usize,
    xlo: f64,
    ylo: f64,
    side: f64,
    /// The index of the first line after the header.
    end: usize,
}

fn starts_with_keyword(line: &str) -> bool {
    content(line)
        .chars()
        .next()
        .is_some_and(|ch| ch.is_ascii_alphabetic())
}

fn parse_lammps_header(lines: &[&str], m: &Scale, err: ErrFn) -> Result<LammpsHeader, ImportError> {
    let number = |line, token, what| number(err, line, token, what);
    let length = |line, token, what: &str| length(m, err, line, token, what);
    let mut atoms: Option<usize> = None;
    let mut box_x: Option<(f64, f64, usize)> = None;
    let mut box_y: Option<(f64, f64, usize)> = None;
    let mut box_z: Option<(f64, f64)> = None;
    let mut k = 1; // the first line is the title
    while k < lines.len() {
        let c = content(lines[k]);
        let words: Vec<&str> = c.split_whitespace().collect();
        match words.as_slice() {
            [] => {}
            [n, "atoms"] => {
                atoms = Some(n.parse().map_err(|_| {
                    err(
                        k + 1,
                        format!("atom count: expected a whole number, got {n:?}"),
                    )
                })?)
            }
            [n, "atom", "types"] => {
                if *n != "1" {
                    return Err(err(
                        k + 1,
                        format!("{n} atom types: sweep's particles are one type"),
                    ));
                }
            }
            [lo, hi, axis @ ("xlo" | "ylo"), _] if words[3] == axis.replacen("lo", "hi", 1) => {
                let name = &axis[..1];
                let bounds = (
                    length(k + 1, lo, &format!("{name}lo"))?,
                    length(k + 1, hi, &format!("{name}hi"))?,
                    k + 1,
                );
                if name == "x" {
                    box_x = Some(bounds);
                } else {
                    box_y = Some(bounds);
                }
            }
            [lo, hi, "zlo", "zhi"] => {
                box_z = Some((number(k + 1, lo, "zlo")?, number(k + 1, hi, "zhi")?))
            }
            [_, _, _, "xy", "xz", "yz"] => {
                return Err(err(k + 1, "a triclinic box: sweep's cell is square".into()))
            }
            _ if starts_with_keyword(lines[k]) => break,
            _ => {
                return Err(err(
                    k + 1,
                    format!("not a header line of a LAMMPS data file: {:?}", lines[k]),
                ))
            }
        }
        k += 1;
    }
    let atoms = atoms.ok_or_else(|| err(0, "no \"N atoms\" line in the header".into()))?;
    let (xlo, xhi, xline) =
        box_x.ok_or_else(|| err(0, "no \"xlo xhi\" line in the header".into()))?;
    let (ylo, yhi, _) = box_y.ok_or_else(|| err(0, "no \"ylo yhi\" line in the header".into()))?;
    let (xside, yside) = (xhi - xlo, yhi - ylo);
    if xside.is_nan() || xside <= 0.0 || (xside - yside).abs() > 1e-12 * xside {
        return Err(err(
            xline,
            format!(
                "the box is {:.6} d by {:.6} d: sweep's periodic cell is square",
                xside, yside
            ),
        ));
    }
    if let Some((zlo, zhi)) = box_z {
        if zlo > 0.0 || zhi < 0.0 {
            return Err(err(
                0,
                format!("the box's z range [{zlo:e}, {zhi:e}] m does not hold the plane z = 0"),
            ));
        }
    }
    Ok(LammpsHeader {
        atoms,
        xlo,
        ylo,
        side: xside,
        end: k,
    })
}

/// The Atoms section (`lines[start..end]`, 0-based indices) into `out`.
fn parse_lammps_atoms(
    lines: &[&str],
    (start, end): (usize, usize),
    h: &LammpsHeader,
    job: &JobParams,
    (m, err): (&Scale, ErrFn),
    out: &mut Parsed,
) -> Result<usize, ImportError> {
    let number = |line, token, what| number(err, line, token, what);
    let length = |line, token, what: &str| length(m, err, line, token, what);
    let (n, side) = (h.atoms, h.side);
    let mut count = 0;
    for (l, raw) in lines.iter().enumerate().take(end).skip(start) {
        let line = l + 1;
        let words: Vec<&str> = content(raw).split_whitespace().collect();
        if words.is_empty() {
            continue;
        }
        if !(words.len() == 7 || words.len() == 10) {
            return Err(err(line, format!("{} columns; atom_style sphere has 7 (id type diameter density x y z) or 10 (with image flags)", words.len())));
        }
        let id: usize = words[0].parse().map_err(|_| {
            err(
                line,
                format!("atom id: expected a whole number, got {:?}", words[0]),
            )
        })?;
        if id == 0 || id > n {
            return Err(err(
                line,
                format!("atom id {id}: expected 1 to {n} (the header's atom count)"),
            ));
        }
        if out.lines[id - 1] != 0 {
            return Err(err(
                line,
                format!("atom id {id} again (first on line {})", out.lines[id - 1]),
            ));
        }
        let diameter = number(line, words[2], "diameter")?;
        let density = number(line, words[3], "density")?;
        check_material(job, line, diameter, Some(density), err)?;
        let px = length(line, words[4], "x")?;
        let py = length(line, words[5], "y")?;
        let pz = number(line, words[6], "z")?;
        if pz != 0.0 {
            return Err(err(
                line,
                format!("z = {pz:e} m: sweep's particles lie in the plane z = 0"),
            ));
        }
        let (ix, iy) = if words.len() == 10 {
            let flag = |t: &str| {
                t.parse::<i64>().map_err(|_| {
                    err(
                        line,
                        format!("image flag: expected a whole number, got {t:?}"),
                    )
                })
            };
            (flag(words[7])?, flag(words[8])?)
        } else {
            (0, 0)
        };
        out.x[id - 1] = px - h.xlo + ix as f64 * side;
        out.y[id - 1] = py - h.ylo + iy as f64 * side;
        out.lines[id - 1] = line;
        count += 1;
    }
    Ok(count)
}

fn parse_lammps(text: &str, job: &JobParams, err: ErrFn) -> Result<Parsed, ImportError> {
    let units = Units::of(&job.model.material);
    let m = Scale::new(units.length_m, 1.0);
    let lines: Vec<&str> = text.lines().collect();
    let h = parse_lammps_header(&lines, &m, err)?;
    let n = h.atoms;
    let mut out = Parsed {
        x: vec![f64::NAN; n],
        y: vec![f64::NAN; n],
        side: h.side,
        lines: vec![0; n],
    };
    let mut seen_atoms = false;
    let mut k = h.end;
    while k < lines.len() {
        let section = content(lines[k]);
        if section.is_empty() {
            k += 1;
            continue;
        }
        let header = k + 1;
        let style = lines[k].split('#').nth(1).map(str::trim);
        // The section's lines: after the blank lines, up to the next keyword.
        k += 1;
        while k < lines.len() && content(lines[k]).is_empty() {
            k += 1;
        }
        let start = k;
        while k < lines.len() && !starts_with_keyword(lines[k]) {
            k += 1;
        }
        match section {
            "Atoms" => {
                if let Some(s) = style.filter(|s| *s != "sphere") {
                    return Err(err(header, format!("Atoms # {s}: expected atom_style sphere (id type diameter density x y z)")));
                }
                seen_atoms = true;
                let count = parse_lammps_atoms(&lines, (start, k), &h, job, (&m, err), &mut out)?;
                if count != n {
                    return Err(err(
                        header,
                        format!("{count} atoms in the Atoms section, the header says {n}"),
                    ));
                }
            }
            "Velocities" | "Masses" => {}
            other => {
                return Err(err(header, format!("section {other:?}: sweep reads Atoms (atom_style sphere) and skips Velocities and Masses")));
            }
        }
    }
    if !seen_atoms {
        return Err(err(0, "no Atoms section".into()));
    }
    Ok(out)
}

fn parse_csv(text: &str, job: &JobParams, err: ErrFn) -> Result<Parsed, ImportError> {
    let units = Units::of(&job.model.material);
    let nm = Scale::new(units.length_m, 1e-9);
    let mut side = None;
    let mut header_seen = false;
    let (mut x, mut y, mut lines) = (Vec::new(), Vec::new(), Vec::new());
    for (l, raw) in text.lines().enumerate() {
        let line = l + 1;
        let t = raw.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(comment) = t.strip_prefix('#') {
            if let Some((key, value)) = comment.split_once('=') {
                if key.trim() == "side_nm" {
                    let v = nm.read(value.trim()).filter(|v| *v > 0.0).ok_or_else(|| {
                        err(
                            line,
                            format!(
                                "side_nm: expected a positive number, got {:?}",
                                value.trim()
                            ),
                        )
                    })?;
                    side = Some(v);
                }
            }
            continue;
        }
        if !header_seen {
            let cols: Vec<&str> = t.split(',').map(str::trim).collect();
            if cols.len() < 2 || cols[0] != "x_nm" || cols[1] != "y_nm" {
                return Err(err(
                    line,
                    format!("expected the header x_nm,y_nm, got {t:?}"),
                ));
            }
            header_seen = true;
            continue;
        }
        let cols: Vec<&str> = t.split(',').map(str::trim).collect();
        if cols.len() < 2 {
            return Err(err(line, format!("expected x_nm,y_nm, got {t:?}")));
        }
        let px = nm
            .read(cols[0])
            .ok_or_else(|| err(line, format!("x_nm: expected a number, got {:?}", cols[0])))?;
        let py = nm
            .read(cols[1])
            .ok_or_else(|| err(line, format!("y_nm: expected a number, got {:?}", cols[1])))?;
        x.push(px);
        y.push(py);
        lines.push(line);
    }
    let side = side.ok_or_else(|| {
        err(
            0,
            "no cell side: expected a line \"# side_nm = L\" before the header".into(),
        )
    })?;
    if !header_seen {
        return Err(err(0, "no header x_nm,y_nm".into()));
    }
    Ok(Parsed { x, y, side, lines })
}

/// Pairs at a centre distance below one diameter (minimum image), the
/// deepest overlap 1 − r (units of d) and its pair. A grid of cells of at
/// least one diameter, O(N); a cell under three cells wide is searched pair
/// by pair (`init::neighbours_within`).
fn overlaps(x: &[f64], y: &[f64], side: f64) -> (usize, f64, (usize, usize)) {
    let cells = (side.floor() as usize).min(4096);
    let mut close: Vec<(usize, usize, f64, f64)> = Vec::new();
    if cells < 3 {
        close = crate::engine::init::neighbours_within(x, y, side, 1.0);
    } else {
        let size = side / cells as f64;
        let cell = |v: f64| ((v / size) as usize).min(cells - 1);
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); cells * cells];
        for k in 0..x.len() {
            members[cell(y[k]) * cells + cell(x[k])].push(k);
        }
        for i in 0..x.len() {
            let (cx, cy) = (cell(x[i]), cell(y[i]));
            // Three cells or more a side: the nine neighbour cells are distinct.
            for oy in [cells - 1, 0, 1] {
                for ox in [cells - 1, 0, 1] {
                    let c = ((cy + oy) % cells) * cells + (cx + ox) % cells;
                    for &j in members[c].iter().filter(|&&j| j > i) {
                        let (dx, _) = nearest_image(x[j] - x[i], side);
                        let (dy, _) = nearest_image(y[j] - y[i], side);
                        if dx * dx + dy * dy < 1.0 {
                            close.push((i, j, dx, dy));
                        }
                    }
                }
            }
        }
    }
    let (mut deepest, mut pair) = (0.0, (0, 0));
    for &(i, j, dx, dy) in &close {
        let h = 1.0 - dx.hypot(dy);
        if h > deepest {
            deepest = h;
            pair = (i, j);
        }
    }
    (close.len(), deepest, pair)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifted_decimals_read_back_to_the_same_double() {
        let mut state = 0x9e3779b97f4a7c15u64;
        for _ in 0..100_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = (state >> 11) as f64 / (1u64 << 53) as f64 * 60.0;
            for k in [-8, 1, 0, -9] {
                assert_eq!(unshifted(&shifted(x, k), k), Some(x), "{x} {k}");
            }
        }
        assert_eq!(power_of_ten(10.0 * 1e-9, 1.0), Some(-8));
        assert_eq!(power_of_ten(10.0 * 1e-9, 1e-9), Some(1));
        assert_eq!(power_of_ten(15.0 * 1e-9, 1.0), None);
        assert_eq!(unshifted("1.5", 1), Some(0.15));
        assert_eq!(unshifted("inf", 0), None);
    }

    #[test]
    fn overlaps_are_found_across_the_boundary() {
        let side = 10.0;
        let x = [0.1, 9.5, 5.0, 5.0];
        let y = [5.0, 5.0, 0.2, 9.0];
        let (count, deepest, pair) = overlaps(&x, &y, side);
        // 0-1 at distance 0.6 across x; 2-3 at 1.2 across y: one pair.
        assert_eq!(count, 1);
        assert!((deepest - 0.4).abs() < 1e-12);
        assert_eq!(pair, (0, 1));
    }
}
