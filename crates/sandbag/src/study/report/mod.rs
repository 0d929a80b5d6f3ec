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

/// A table of results against laws: each row's result, reference, law, our value and the
/// verdict with its reason (the impact laws', the stiffness study's).
pub(crate) fn law_table(html: &mut String, rows: &[crate::study::impact_laws::LawRow]) {
    use std::fmt::Write as _;
    html.push_str("<table class=\"cmp\"><thead><tr><th>result</th><th>reference</th><th>law</th><th>sandbag</th><th>verdict</th></tr></thead><tbody>");
    for r in rows {
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{} ({})</td></tr>",
            esc(&r.what),
            esc(&r.reference),
            esc(&r.law),
            esc(&r.ours),
            esc(&r.verdict.word().replace(' ', "-")),
            esc(r.verdict.word()),
            esc(&r.why)
        );
    }
    html.push_str("</tbody></table>");
}

/// HTML-escape a text.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
