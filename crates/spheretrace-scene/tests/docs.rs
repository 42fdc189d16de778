//! `docs/scenes.md` is generated from the registered functions and
//! `examples/README.md` from the examples' header comments; these tests
//! fail when a committed page is stale. Regenerate both with
//! `UPDATE_DOCS=1 cargo test -p spheretrace-scene --test docs`.

use std::path::Path;

use spheretrace_scene::{reference_markdown, signatures};

fn page() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenes.md")
}

/// Compares `path` with `want`, or writes it under `UPDATE_DOCS=1`.
fn check_page(path: &Path, want: &str) {
    if std::env::var_os("UPDATE_DOCS").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, want).unwrap();
        return;
    }
    let have = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        have == want,
        "{} is stale: regenerate it with `UPDATE_DOCS=1 cargo test -p spheretrace-scene --test docs`",
        path.display()
    );
}

#[test]
fn the_committed_reference_is_current() {
    check_page(&page(), &reference_markdown());
}

/// `examples/README.md`: each example's header comment and its picture.
fn examples_readme() -> String {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "rhai").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    let mut s = String::from(
        "<!-- Generated from the header comments of examples/*.rhai by\n     \
         `UPDATE_DOCS=1 cargo test -p spheretrace-scene --test docs`. Do not edit by hand. -->\n\n\
         # Examples\n\n\
         Scene scripts for `spheretrace render`, one per feature group; the language is described in\n\
         [docs/scenes.md](../docs/scenes.md). Each picture is the example's golden image (192×128, one\n\
         sample per pixel), checked by `cargo test -p spheretrace-scene --test golden` and regenerated\n\
         with `UPDATE_GOLDEN=1`.\n",
    );
    for name in names {
        let src = std::fs::read_to_string(dir.join(format!("{name}.rhai"))).unwrap();
        s.push_str(&format!("\n## {name}\n\n![{name}](gallery/{name}.png)\n\n"));
        let mut usage = false;
        for line in src.lines().take_while(|l| l.starts_with("//")) {
            let text = line.trim_start_matches("//");
            let text = text.strip_prefix(' ').unwrap_or(text);
            usage |= text.contains("spheretrace render");
            s.push_str(text.trim_end());
            s.push('\n');
        }
        if !usage {
            s.push_str(&format!("\n    spheretrace render examples/{name}.rhai -o {name}.png\n"));
        }
    }
    s
}

#[test]
fn the_examples_readme_is_current() {
    check_page(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/README.md"), &examples_readme());
}

#[test]
fn every_function_is_documented() {
    let doc = reference_markdown();
    for sig in signatures() {
        assert!(doc.contains(&format!("`{sig}`")), "{sig} is not in the reference");
    }
    for key in ["`eye`", "`softness`", "`max_steps`", "`reflectivity`", "`horizon`", "`max_nodes`"] {
        assert!(doc.contains(key), "{key} is not in the reference");
    }
}

#[test]
fn the_rhai_snippets_in_the_reference_load() {
    let doc = reference_markdown();
    let mut n = 0;
    for block in doc.split("```rhai\n").skip(1) {
        let code = block.split("```").next().unwrap();
        spheretrace_scene::load_str(code, "docs/scenes.md", &spheretrace_scene::LoadOptions::default())
            .unwrap_or_else(|e| panic!("{code}\n{e}"));
        n += 1;
    }
    assert!(n >= 2, "found {n} snippets");
}
