//! The SVG that plotters writes, made compact without changing the picture: runs of
//! consecutive elements drawn alike (the light grid's lines, the segments of a force-chain
//! picture, a plate map's cells) become one `<path>`, every line and outline is written as
//! a path of moves from point to point, a point repeated at the same pixel is dropped, and
//! a text's size is written to a hundredth of a pixel. plotters writes one element per
//! primitive (a study's report was 131 figures, 21.7 MB); no maintained crate rewrites SVG
//! at this level without a full renderer's tree (usvg), so this reads plotters' own
//! one-element-a-line output and passes any line it does not know through unchanged.

use std::fmt::Write as _;

/// One self-closing element on one line: its name and attributes in their order.
struct Element<'a> {
    name: &'a str,
    attrs: Vec<(&'a str, &'a str)>,
}

fn parse(line: &str) -> Option<Element<'_>> {
    let body = line.trim().strip_prefix('<')?.strip_suffix("/>")?;
    if body.contains('<') || body.contains('>') {
        return None;
    }
    let (name, mut rest) = body.split_once(' ')?;
    let mut attrs = Vec::new();
    loop {
        rest = rest.trim_start();
        if rest.is_empty() {
            break;
        }
        let (key, after) = rest.split_once("=\"")?;
        let (value, after) = after.split_once('"')?;
        attrs.push((key.trim(), value));
        rest = after;
    }
    Some(Element { name, attrs })
}

impl Element<'_> {
    fn get(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|a| a.0 == key).map(|a| a.1)
    }
    /// The subpath this element draws (`d` syntax), the attributes that say how, and
    /// whether it may join a run of elements drawn alike: lines, and polylines, polygons and
    /// filled rectangles at full opacity (at part opacity, two overlapping pieces of one
    /// path would be blended once, not twice: such an element becomes a path of its own).
    fn as_path(&self) -> Option<(String, String, bool)> {
        let style = |skip: &[&str]| {
            let mut s = String::new();
            for (k, v) in &self.attrs {
                if !skip.contains(k) {
                    let _ = write!(s, " {k}=\"{v}\"");
                }
            }
            s
        };
        let opaque = self.get("opacity") == Some("1");
        match self.name {
            "line" => {
                let (x1, y1) = (int(self.get("x1")?)?, int(self.get("y1")?)?);
                let (x2, y2) = (int(self.get("x2")?)?, int(self.get("y2")?)?);
                let style = style(&["x1", "y1", "x2", "y2"]);
                let d = format!("M{x1} {y1}l{} {}", x2 - x1, y2 - y1);
                Some((format!(" fill=\"none\"{style}"), d, true))
            }
            "polyline" => Some((style(&["points"]), subpath(self.get("points")?)?, opaque)),
            "polygon" => {
                let d = subpath(self.get("points")?)? + "z";
                Some((style(&["points"]), d, opaque))
            }
            "rect" if opaque && self.get("stroke") == Some("none") => {
                let (x, y) = (int(self.get("x")?)?, int(self.get("y")?)?);
                let (w, h) = (int(self.get("width")?)?, int(self.get("height")?)?);
                let style = style(&["x", "y", "width", "height"]);
                Some((style, format!("M{x} {y}h{w}v{h}h{}z", -w), true))
            }
            _ => None,
        }
    }
}

/// A coordinate as plotters writes it: a whole number of pixels.
fn int(v: &str) -> Option<i64> {
    v.parse().ok()
}

/// `points="x,y x,y ..."` as `Mx yldx dy dx dy...` (each point from the one before it, the
/// shortest form), a point at the same place as the one before it dropped.
fn subpath(points: &str) -> Option<String> {
    let mut d = String::new();
    let mut last: Option<(i64, i64)> = None;
    let mut moved = false;
    for p in points.split_whitespace() {
        let (x, y) = p.split_once(',')?;
        let (x, y) = (int(x)?, int(y)?);
        match last {
            None => {
                let _ = write!(d, "M{x} {y}");
            }
            Some(l) if l == (x, y) => continue,
            Some((lx, ly)) => {
                let _ = write!(d, "{}{} {}", if moved { " " } else { "l" }, x - lx, y - ly);
                moved = true;
            }
        }
        last = Some((x, y));
    }
    (!d.is_empty()).then_some(d)
}

/// A text's `font-size="14.516129032258064"` to two decimals (a hundredth of a pixel).
fn short_font_size(line: &str) -> std::borrow::Cow<'_, str> {
    const KEY: &str = " font-size=\"";
    let Some(at) = line.find(KEY) else {
        return line.into();
    };
    let from = at + KEY.len();
    let Some(len) = line[from..].find('"') else {
        return line.into();
    };
    let Ok(v) = line[from..from + len].parse::<f64>() else {
        return line.into();
    };
    let short = format!("{:.2}", v);
    let short = short.trim_end_matches('0').trim_end_matches('.');
    format!("{}{short}{}", &line[..from], &line[from + len..]).into()
}

/// `svg` as plotters wrote it, compact: the same picture.
pub fn compact(svg: &str) -> String {
    let mut out = String::with_capacity(svg.len() / 4);
    let mut run: Option<(String, String)> = None;
    let flush = |out: &mut String, run: &mut Option<(String, String)>| {
        if let Some((style, d)) = run.take() {
            let _ = writeln!(out, "<path{style} d=\"{d}\"/>");
        }
    };
    for line in svg.lines() {
        match parse(line).as_ref().and_then(Element::as_path) {
            Some((style, d, true)) => match &mut run {
                Some((s, acc)) if *s == style => acc.push_str(&d),
                _ => {
                    flush(&mut out, &mut run);
                    run = Some((style, d));
                }
            },
            Some((style, d, false)) => {
                flush(&mut out, &mut run);
                let _ = writeln!(out, "<path{style} d=\"{d}\"/>");
            }
            None => {
                flush(&mut out, &mut run);
                out.push_str(&short_font_size(line));
                out.push('\n');
            }
        }
    }
    flush(&mut out, &mut run);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SVG: &str = r##"<svg width="100" height="100" viewBox="0 0 100 100" xmlns="http://www.w3.org/2000/svg">
<rect x="0" y="0" width="100" height="100" opacity="1" fill="#FFFFFF" stroke="none"/>
<line opacity="0.1" stroke="#000000" stroke-width="1" x1="6" y1="53" x2="6" y2="3"/>
<line opacity="0.1" stroke="#000000" stroke-width="1" x1="9" y1="53" x2="9" y2="3"/>
<text x="17" y="13" dy="0.76em" font-size="14.516129032258064" opacity="1" fill="#000000">
H = 0 cm
</text>
<polyline fill="none" opacity="1" stroke="#D62728" stroke-width="2" points="20,51 20,51 30,51 "/>
<polyline fill="none" opacity="1" stroke="#D62728" stroke-width="2" points="40,5 41,6 "/>
<polyline fill="none" opacity="1" stroke="#1F77B4" stroke-width="2" points="40,5 41,6 "/>
<polyline fill="none" opacity="0.3" stroke="#1F77B4" stroke-width="1" points="1,1 1,1 2,2 3,1 "/>
<polyline fill="none" opacity="0.3" stroke="#1F77B4" stroke-width="1" points="1,1 2,2 "/>
<polygon opacity="0.2" fill="#1F77B4" points="1,1 1,1 2,2 3,1"/>
<rect x="2" y="3" width="4" height="5" opacity="1" fill="#FF0000" stroke="none"/>
<rect x="6" y="3" width="4" height="5" opacity="1" fill="#FF0000" stroke="none"/>
<rect x="2" y="3" width="4" height="5" opacity="1" fill="none" stroke="#000000"/>
</svg>
"##;

    /// Runs drawn alike join one path; a part-opacity polyline or polygon becomes a path of
    /// its own; text and stroked rectangles are left as they are; repeated points go.
    #[test]
    fn runs_drawn_alike_become_one_path_and_nothing_else_changes() {
        let c = compact(SVG);
        let want = r##"<svg width="100" height="100" viewBox="0 0 100 100" xmlns="http://www.w3.org/2000/svg">
<path opacity="1" fill="#FFFFFF" stroke="none" d="M0 0h100v100h-100z"/>
<path fill="none" opacity="0.1" stroke="#000000" stroke-width="1" d="M6 53l0 -50M9 53l0 -50"/>
<text x="17" y="13" dy="0.76em" font-size="14.52" opacity="1" fill="#000000">
H = 0 cm
</text>
<path fill="none" opacity="1" stroke="#D62728" stroke-width="2" d="M20 51l10 0M40 5l1 1"/>
<path fill="none" opacity="1" stroke="#1F77B4" stroke-width="2" d="M40 5l1 1"/>
<path fill="none" opacity="0.3" stroke="#1F77B4" stroke-width="1" d="M1 1l1 1 1 -1"/>
<path fill="none" opacity="0.3" stroke="#1F77B4" stroke-width="1" d="M1 1l1 1"/>
<path opacity="0.2" fill="#1F77B4" d="M1 1l1 1 1 -1z"/>
<path opacity="1" fill="#FF0000" stroke="none" d="M2 3h4v5h-4zM6 3h4v5h-4z"/>
<rect x="2" y="3" width="4" height="5" opacity="1" fill="none" stroke="#000000"/>
</svg>
"##;
        assert_eq!(c, want);
    }

    #[test]
    fn a_line_it_cannot_read_passes_through() {
        for odd in [
            "<polyline opacity=\"1\" points=\"1,2 3\"/>",
            "<line opacity=\"1\" x1=\"a\" y1=\"1\" x2=\"2\" y2=\"3\"/>",
            "<rect x=\"1\" opacity=\"1\" stroke=\"none\"/>",
            "<rect x=\"1.5\" y=\"1\" width=\"2\" height=\"2\" opacity=\"1\" stroke=\"none\"/>",
            "<polyline opacity=\"1\" points=\"\"/>",
        ] {
            assert_eq!(compact(odd), format!("{odd}\n"), "{odd}");
        }
    }
}
