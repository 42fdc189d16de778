//! `docs/scenes.md` is generated from the registered functions; this test
//! fails when the committed page is stale. Regenerate it with
//! `UPDATE_DOCS=1 cargo test -p spheretrace-scene --test docs`.

use std::path::Path;

use spheretrace_scene::{reference_markdown, signatures};

fn page() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenes.md")
}

#[test]
fn the_committed_reference_is_current() {
    let want = reference_markdown();
    if std::env::var_os("UPDATE_DOCS").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(page().parent().unwrap()).unwrap();
        std::fs::write(page(), &want).unwrap();
        return;
    }
    let have = std::fs::read_to_string(page()).unwrap_or_default();
    assert!(
        have == want,
        "docs/scenes.md is stale: regenerate it with `UPDATE_DOCS=1 cargo test -p spheretrace-scene --test docs`"
    );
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
