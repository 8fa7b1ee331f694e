//! The analysis of MODEL.md §5 and what shows it: the fits on synthetic
//! data and `sweep analyze`, `sweep plot`'s figures, `sweep report`'s page.

mod fits;
mod plot;
mod report;
