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
pub(crate) fn law_table<'a>(
    html: &mut String,
    rows: impl Iterator<Item = ([&'a str; 4], crate::study::stats::Verdict, &'a str)>,
) {
    use std::fmt::Write as _;
    html.push_str("<table class=\"cmp\"><thead><tr><th>result</th><th>reference</th><th>law</th><th>sandbag</th><th>verdict</th></tr></thead><tbody>");
    for ([what, reference, law, ours], verdict, why) in rows {
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{} ({})</td></tr>",
            esc(what),
            esc(reference),
            esc(law),
            esc(ours),
            esc(&verdict.word().replace(' ', "-")),
            esc(verdict.word()),
            esc(why)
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
