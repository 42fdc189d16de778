//! `docs/operators.md` is generated from the catalogue; this test fails
//! when the committed page is stale. Regenerate with
//! `UPDATE_DOCS=1 cargo test -p spheretrace-core --test docs`.

use std::collections::HashSet;
use std::path::PathBuf;

use spheretrace_core::catalog;

fn page() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/operators.md")
}

#[test]
fn operators_page_is_up_to_date() {
    let generated = catalog::markdown();
    let path = page();
    if std::env::var_os("UPDATE_DOCS").is_some() {
        std::fs::write(&path, &generated).expect("write docs/operators.md");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "docs/operators.md is stale; regenerate it with \
         `UPDATE_DOCS=1 cargo test -p spheretrace-core --test docs`"
    );
}

#[test]
fn catalogue_entries_are_complete_and_unique() {
    let mut names = HashSet::new();
    for info in catalog::all() {
        assert!(names.insert(info.name), "duplicate catalogue name {}", info.name);
        assert!(!info.summary.is_empty() && !info.formula.is_empty(), "{} lacks text", info.name);
        assert!(!info.source.is_empty() && !info.lipschitz.is_empty(), "{} lacks source", info.name);
        for p in info.params {
            assert!(!p.doc.is_empty() && !p.ty.is_empty(), "{}.{} undocumented", info.name, p.name);
        }
    }
    for must in ["sphere", "box", "plane", "union", "intersection", "difference", "smooth_union", "translate"] {
        assert!(catalog::find(must).is_some(), "{must} missing from the catalogue");
    }
    for must in ["rotate_x", "rotate_y", "rotate_z", "scale", "twist", "bend", "repeat", "round", "onion"] {
        assert!(catalog::find(must).is_some(), "{must} missing from the catalogue");
    }
}

/// The Markdown files of the repository: the README, `docs/`, `examples/`,
/// `perf/` and the crates' own pages.
fn markdown_files(root: &std::path::Path) -> Vec<PathBuf> {
    fn walk(dir: &std::path::Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for entry in entries.flatten() {
            let path = entry.path();
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if name.starts_with('.') || name == "target" || name == "node_modules" {
                continue;
            }
            if path.is_dir() {
                walk(&path, out);
            } else if name.ends_with(".md") {
                out.push(path);
            }
        }
    }
    let mut out = vec![root.join("README.md")];
    for dir in ["docs", "examples", "perf", "crates"] {
        walk(&root.join(dir), &mut out);
    }
    out.sort();
    out
}

/// Every relative link `[text](target)` or image `![alt](target)` in the
/// repository's Markdown names a file or folder that exists.
#[test]
fn markdown_links_name_files_that_exist() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut broken = Vec::new();
    let mut checked = 0;
    for file in markdown_files(&root) {
        let text = std::fs::read_to_string(&file).expect("read a Markdown file");
        let mut in_code = false;
        for (line_no, line) in text.lines().enumerate() {
            if line.trim_start().starts_with("```") {
                in_code = !in_code;
                continue;
            }
            if in_code {
                continue;
            }
            let mut rest = line;
            while let Some(at) = rest.find("](") {
                let after = &rest[at + 2..];
                let Some(end) = after.find(')') else { break };
                let target = after[..end].split_whitespace().next().unwrap_or("");
                rest = &after[end..];
                let path = target.split('#').next().unwrap_or("");
                if path.is_empty() || path.contains("://") || path.starts_with("mailto:") {
                    continue;
                }
                checked += 1;
                let resolved = file.parent().expect("a file has a folder").join(path);
                if !resolved.exists() {
                    let shown = file.strip_prefix(&root).unwrap_or(&file).display().to_string();
                    broken.push(format!("{shown}:{}: {target}", line_no + 1));
                }
            }
        }
    }
    assert!(checked > 20, "only {checked} links found: is the walk right?");
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

/// No page sends users to a file of the repository that does not exist
/// (a bare name such as `DEVELOPERS.md` in the text, not only in links).
#[test]
fn markdown_names_no_missing_page() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut missing = Vec::new();
    for file in markdown_files(&root) {
        let text = std::fs::read_to_string(&file).expect("read a Markdown file");
        for word in text.split(|c: char| c.is_whitespace() || "()[]`,;:*\"'".contains(c)) {
            let word = word.trim_end_matches('.');
            if !word.ends_with(".md") || word.contains("://") || word.contains('*') {
                continue;
            }
            let near = file.parent().expect("a file has a folder").join(word);
            let from_root = root.join(word);
            let in_docs = root.join("docs").join(word);
            let in_a_crate = std::fs::read_dir(root.join("crates"))
                .into_iter()
                .flatten()
                .flatten()
                .any(|krate| krate.path().join(word).exists());
            if !(near.exists() || from_root.exists() || in_docs.exists() || in_a_crate) {
                let shown = file.strip_prefix(&root).unwrap_or(&file).display().to_string();
                missing.push(format!("{shown}: {word}"));
            }
        }
    }
    assert!(missing.is_empty(), "pages named but missing:\n{}", missing.join("\n"));
}
