//! Every relative link in README.md and the docs resolves to a file of the
//! repository that git does not ignore (in a clean clone: a committed file),
//! and no link leaves the repository.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .canonicalize()
        .unwrap()
}

/// README.md and every Markdown file under docs/, scenes/ and tests/data/.
fn documents() -> Vec<PathBuf> {
    fn walk(dir: &Path, found: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, found);
            } else if path.extension().is_some_and(|e| e == "md") {
                found.push(path);
            }
        }
    }
    let root = root();
    let mut found = vec![root.join("README.md")];
    for dir in ["docs", "scenes", "tests/data"] {
        walk(&root.join(dir), &mut found);
    }
    found.sort();
    found
}

/// The targets of a Markdown text's inline links and images, `[t](target)`
/// and `![t](target "title")`, and of HTML `src="…"` / `href="…"`.
fn link_targets(text: &str) -> Vec<String> {
    let mut targets = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("](") {
        rest = &rest[at + 2..];
        if let Some(end) = rest.find(')') {
            let target = rest[..end].split_whitespace().next().unwrap_or("");
            targets.push(target.trim_matches(['<', '>']).to_string());
        }
    }
    for attribute in ["src=\"", "href=\""] {
        let mut rest = text;
        while let Some(at) = rest.find(attribute) {
            rest = &rest[at + attribute.len()..];
            if let Some(end) = rest.find('"') {
                targets.push(rest[..end].to_string());
            }
        }
    }
    targets
}

fn is_external(target: &str) -> bool {
    target.is_empty()
        || target.starts_with('#')
        || target.contains("://")
        || target.starts_with("mailto:")
}

fn ignored_by_git(root: &Path, path: &Path) -> bool {
    std::process::Command::new("git")
        .arg("-C")
        .arg(root)
        .args(["check-ignore", "-q"])
        .arg(path)
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn every_relative_link_resolves_to_a_file_of_the_repository() {
    let root = root();
    let mut broken = Vec::new();
    let mut checked = 0;
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        let shown = doc.strip_prefix(&root).unwrap().display().to_string();
        for target in link_targets(&text) {
            if is_external(&target) {
                continue;
            }
            checked += 1;
            let file = target.split('#').next().unwrap();
            let path = doc.parent().unwrap().join(file);
            match path.canonicalize() {
                Ok(p) if !p.starts_with(&root) => {
                    broken.push(format!("{shown}: {target} leaves the repository"))
                }
                Ok(p) if ignored_by_git(&root, &p) => broken.push(format!(
                    "{shown}: {target} is ignored by git, so a clone does not have it"
                )),
                Ok(_) => {}
                Err(_) => broken.push(format!("{shown}: {target} does not exist")),
            }
        }
    }
    assert!(
        checked > 20,
        "only {checked} links found: is the parser right?"
    );
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_link_parser_finds_links_images_and_html() {
    let text = "see [a](docs/a.md#x) and ![p](b.png \"t\"), <img src=\"c.gif\"> [w](https://x.org)";
    assert_eq!(
        link_targets(text),
        ["docs/a.md#x", "b.png", "https://x.org", "c.gif"]
    );
}

/// README's table of render flags shows the defaults `Settings::default()`
/// has (the one definition), so the two cannot drift apart.
#[test]
fn the_readme_flag_table_shows_the_real_defaults() {
    use caustics::render::ModeName;
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let d = caustics::Settings::default();
    let expected = [
        ("--photons", d.photon_map_side.to_string()),
        ("--size", d.size.to_string()),
        ("--depth", d.trace_depth.to_string()),
        ("--epsilon", d.gather_radius_fraction.to_string()),
        ("--alpha", format!("{:.3}", d.alpha)),
        ("--gather", d.gather.name()),
        ("--sort", d.sort.name()),
        ("--emit", d.emit.name()),
        ("--kernel", d.kernel.name()),
        ("--aov", d.output.name()),
        ("--pass2", d.pass2.name()),
        ("--estimator", d.estimator.name()),
        ("--splat", d.splat.name()),
    ];
    for (flag, default) in expected {
        let row = readme
            .lines()
            .find(|l| l.starts_with(&format!("| `{flag} ")))
            .unwrap_or_else(|| panic!("README has no row for {flag}"));
        let cell = row.split(" | ").nth(1).unwrap_or("").trim();
        assert_eq!(cell, default, "README's default for {flag}: {row}");
    }
}
