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
