//! A study's report: the comparison with the paper (`comparison`), the figures (`figures`,
//! the energy budget's in `energy`), the page (`html`).

pub mod comparison;
mod energy;
pub mod figures;
pub mod html;
mod stiffness;

pub use crate::study::result::{CaseSnap, StudyKind, StudyResult};
pub use comparison::{Comparison, comparisons};
pub use figures::figures;
pub use html::write_report;

/// HTML-escape a text.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
