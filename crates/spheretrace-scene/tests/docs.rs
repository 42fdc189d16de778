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
         [docs/scenes.md](../docs/scenes.md). Each picture is the example rendered at 480×320 with\n\
         `--spp 3` (`UPDATE_GALLERY=1 cargo test -p spheretrace-scene --test golden gallery` renders\n\
         them all); `cargo test -p spheretrace-scene --test golden` compares smaller renders with the\n\
         references in `crates/spheretrace-scene/tests/golden/`.\n",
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

/// The README opens with a picture, shows gallery pictures at least 480
/// pixels wide, and states the exit codes.
#[test]
fn the_readme_opens_with_a_picture_and_documents_exit_codes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let first = readme.lines().find(|l| !l.trim().is_empty() && !l.starts_with('#')).unwrap();
    assert!(first.starts_with("!["), "the first thing after the title is a picture: {first}");
    let mut n = 0;
    for part in readme.split("](examples/gallery/").skip(1) {
        let name = part.split(')').next().unwrap();
        let file = std::fs::File::open(root.join("examples/gallery").join(name)).unwrap();
        let info = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap();
        assert!(info.info().width >= 480, "{name} is {} pixels wide", info.info().width);
        n += 1;
    }
    assert!(n >= 8, "{n} gallery pictures");
    assert!(readme.contains("**2** for a") && readme.contains("**1** when the run itself fails"));
}

/// The language reference says up front that integers divide to an
/// integer, and gives the units of the angles that are not degrees.
#[test]
fn the_reference_warns_about_integer_division_and_names_units() {
    let doc = reference_markdown();
    let values = doc.split("## Values").nth(1).unwrap().split("\n## ").next().unwrap();
    assert!(values.contains("**integers divide to an integer**") && values.contains("`1/2` is `0`"), "{values}");
    assert!(doc.contains("| `k` | float | twist in radians per unit of y (not degrees) |"));
    assert!(doc.contains("| `k` | float | bend in radians per unit of x (not degrees) |"));
    assert!(doc.contains("| `h` | float | hue in turns, not degrees"));
    assert!(doc.contains("| `radius` | float | radius r >= 0 (0 is an empty shape, and loading warns) |"));
}
