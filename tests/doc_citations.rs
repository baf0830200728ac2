//! Every comment in `src/` and `fmu/src/` that cites a section of a
//! document (`docs/derivation.md §6.4`, `conventions.md §3`) cites a section
//! that exists in `docs/`, and none cites the contract, which is not in the
//! repository.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Whether `doc` has a heading numbered `section` (`## 6. …`, `### 6.4 …`).
fn has_section(doc: &str, section: &str) -> bool {
    doc.lines().any(|l| {
        let Some(title) = l.trim_start_matches('#').strip_prefix(' ') else {
            return false;
        };
        if !l.starts_with('#') {
            return false;
        }
        let Some(rest) = title.strip_prefix(section) else {
            return false;
        };
        // `6` must not match `6.4` or `60`.
        rest.starts_with(' ')
            || (rest.starts_with('.') && !rest[1..].starts_with(|c: char| c.is_ascii_digit()))
    })
}

/// The `(document, section)` pairs cited in `text`: `<name>.md §N[.M]`.
fn citations(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (at, _) in text.match_indices(".md §") {
        let name_start = text[..at]
            .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))
            .map_or(0, |i| i + 1);
        let name = &text[name_start..at];
        let after = &text[at + ".md §".len()..];
        let section: String = after
            .chars()
            .take_while(|c| c.is_ascii_digit() || *c == '.')
            .collect();
        let section = section.trim_end_matches('.').to_string();
        out.push((format!("{name}.md"), section));
    }
    out
}

#[test]
fn every_cited_section_exists() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    rust_files(&root().join("fmu/src"), &mut files);
    let mut checked = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(
            !text.contains("contract §"),
            "{} cites the contract, which is not in the repository",
            f.display()
        );
        for (doc, section) in citations(&text) {
            let path = root().join("docs").join(&doc);
            let body = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{} cites {doc}: {e}", f.display()));
            assert!(
                !section.is_empty(),
                "{} cites {doc} § without a number",
                f.display()
            );
            assert!(
                has_section(&body, &section),
                "{} cites {doc} §{section}, which has no such heading",
                f.display()
            );
            checked += 1;
        }
    }
    // The conventions are cited from the code (hinges, rotations, state).
    assert!(checked >= 40, "only {checked} citations found");
}

#[test]
fn section_headings_are_matched_exactly() {
    let doc = "# T\n## 1. One\n## 10. Ten\n### 6.4 Sub\n";
    assert!(has_section(doc, "1"));
    assert!(has_section(doc, "10"));
    assert!(has_section(doc, "6.4"));
    assert!(!has_section(doc, "6"));
    assert!(!has_section(doc, "2"));
    assert_eq!(
        citations("see docs/derivation.md §6.4, eq. (6.4) and conventions.md §3."),
        [
            ("derivation.md".to_string(), "6.4".to_string()),
            ("conventions.md".to_string(), "3".to_string())
        ]
    );
}
