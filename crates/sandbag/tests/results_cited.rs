//! Every `results/...` path the code and the docs cite exists: a campaign moved or renamed
//! leaves no reader at a dead link.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with('.') || name == "target" || name == "results" {
            continue;
        }
        if p.is_dir() {
            files(&p, out);
        } else if ["md", "rs", "sh", "py", "toml"]
            .iter()
            .any(|x| p.extension().is_some_and(|e| e == *x))
        {
            out.push(p);
        }
    }
}

#[test]
fn every_results_path_cited_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut all = Vec::new();
    files(&root, &mut all);
    assert!(all.len() > 50, "the repository's files: {}", all.len());
    let mut missing = Vec::new();
    for f in &all {
        let Ok(text) = std::fs::read_to_string(f) else {
            continue;
        };
        for (i, _) in text.match_indices("results/") {
            // The path: from "results/" to the first character no path holds.
            let rest = &text[i..];
            let end = rest
                .find(|c: char| !(c.is_ascii_alphanumeric() || "._-/".contains(c)))
                .unwrap_or(rest.len());
            let path = rest[..end].trim_end_matches(['.', '/']);
            // Only a campaign's own path (results/<name>...), not the word in prose.
            if path.len() <= "results/".len() || path.contains("//") {
                continue;
            }
            // A path built at run time, not a citation (a format string's "results/{...}").
            if rest[end..].starts_with('{')
                || rest[end..].starts_with('<')
                || rest[end..].starts_with('*')
            {
                continue;
            }
            if !root.join(path).exists() {
                missing.push(format!(
                    "{}: {path}",
                    f.strip_prefix(&root).unwrap_or(f).display()
                ));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "cited but missing:\n{}",
        missing.join("\n")
    );
}
