//! The layout the course promises (issue 18): the engine (`src/`) names no chapter and no part of
//! the application, the chapters name no part of the application, and a chapter's main file holds
//! its algorithm: no `unsafe`, no prefetching, no hand-packed records (those live beside it or in
//! the engine, and its header says where).

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(rust_files(&p));
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// The lines of `file` that are code (comments and doc comments left out).
fn code_lines(file: &Path) -> Vec<(usize, String)> {
    std::fs::read_to_string(file)
        .unwrap()
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split("//").next().unwrap_or("").to_string()))
        .filter(|(_, l)| !l.trim().is_empty())
        .collect()
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_engine_names_no_chapter_and_no_tool() {
    let mut bad = Vec::new();
    for f in rust_files(&root().join("src")) {
        if f.ends_with("lib.rs") {
            continue; // declares the three layers
        }
        for (n, l) in code_lines(&f) {
            if l.contains("crate::chapters") || l.contains("crate::app") || l.contains("crate::exercises") {
                bad.push(format!("{}:{n}: {}", f.display(), l.trim()));
            }
        }
    }
    assert!(bad.is_empty(), "the engine must not use the chapters or the application:\n{}", bad.join("\n"));
}

#[test]
fn no_chapter_uses_the_application() {
    let mut bad = Vec::new();
    for f in rust_files(&root().join("chapters")) {
        for (n, l) in code_lines(&f) {
            if l.contains("crate::app") {
                bad.push(format!("{}:{n}: {}", f.display(), l.trim()));
            }
        }
    }
    assert!(bad.is_empty(), "chapters must not use the application:\n{}", bad.join("\n"));
}

/// The main file of every chapter: the files `chapters/mod.rs` registers, less the code it lists
/// as living beside a chapter (records, stores, shared subpaths) and the diagrams.
fn chapter_main_files() -> Vec<PathBuf> {
    let m = std::fs::read_to_string(root().join("chapters/mod.rs")).unwrap();
    let beside = ["record.rs", "light_vertices.rs", "diagram.rs"];
    m.lines()
        .filter_map(|l| l.split('"').nth(1).filter(|p| p.ends_with(".rs")))
        .filter(|p| !beside.iter().any(|b| p.ends_with(b)))
        .map(|p| root().join("chapters").join(p))
        .collect()
}

#[test]
fn chapter_main_files_hold_no_performance_machinery() {
    let files = chapter_main_files();
    assert!(files.len() >= 10, "{files:?}");
    let mut bad = Vec::new();
    for f in &files {
        for (n, l) in code_lines(f) {
            // `unsafe`, prefetch intrinsics, and records packed by hand with shifts and masks of bits.
            let packing = l.contains("to_bits()") || l.contains("from_bits(") || (l.contains(" << ") && l.contains(" & ")) || l.contains(" >> ");
            if l.contains("unsafe") || l.contains("prefetch") || l.contains("_mm_") || packing {
                bad.push(format!("{}:{n}: {}", f.display(), l.trim()));
            }
        }
    }
    assert!(bad.is_empty(), "performance machinery in a chapter's main file:\n{}", bad.join("\n"));
}

#[test]
fn every_chapter_file_opens_with_its_header() {
    for f in chapter_main_files().iter().chain(rust_files(&root().join("chapters")).iter().filter(|p| p.ends_with("diagram.rs"))) {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(text.starts_with("//!"), "{} must open with a //! header", f.display());
    }
}
