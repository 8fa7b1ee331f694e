//! Section 5: the six figures of `sweep plot` as inline SVG, and pictures of
//! the packings the campaign's jobs recorded.

use super::html::Html;
use super::{Applies, Page, SECTIONS};
use crate::analysis::data::variant_name;

/// What each of `plot::FIGURES` shows (its caption).
const CAPTIONS: [&str; 6] = [
    "Figure 1: pressure against time over the whole job for one rate, every run and the mean, the phases shaded.",
    "Figure 2: densification p(ρ) with ±1 s.e.m. bands and the asymptote, and a low-pressure zoom.",
    "Figure 3: Δp(ρ) against the reference rate with the fitted c_v(ρ − ρ₀)^β and the quasi-static line.",
    "Figure 4: dynamic minus static pressure against the strain rate at ρ = 0.80, 0.85, 0.90, 0.95, data and model.",
    "Figure 5: the relaxation of every rate with its fitted law.",
    "Figure 6: coordination k_av(ρ) with the fit a + bρ².",
];

pub fn section(h: &mut Html, page: &Page) {
    let (id, title) = SECTIONS[4];
    h.section(id, title, |h| {
        match &page.figures {
            Applies::No(why) => h.not_applicable(why),
            Applies::Yes(f) => {
                h.paragraph(&format!(
                    "The six figures of `sweep plot` for variant {}, drawn from the analysis of section 3.",
                    variant_name(&f.variant)
                ));
                for (k, (name, svg)) in f.figures.iter().enumerate() {
                    match svg {
                        Ok(svg) => h.svg_figure(name, svg, CAPTIONS[k.min(5)]),
                        Err(e) => h.not_applicable(&format!("{name}: could not be drawn: {e}")),
                    }
                }
            }
        }
        h.element("h3", "", "Packings");
        match &page.pictures {
            Applies::No(why) => h.not_applicable(why),
            Applies::Yes(pictures) => {
                h.paragraph(
                    "Recorded snapshots, restored from their stored states: disks coloured by their contact \
                     pressure, force chains as lines of width ∝ normal force, bonds marked.",
                );
                h.open("div", "class=\"pictures\"");
                for (k, p) in pictures.iter().enumerate() {
                    h.svg_figure(&format!("packing-{k}"), &p.svg, &p.caption);
                }
                h.close("div");
            }
        }
    });
}
