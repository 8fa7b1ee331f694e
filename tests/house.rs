//! The house rules of ARCHITECTURE.md, checked on the sources: which module
//! may use which, who speaks SQL, who prints, who spawns threads and runs
//! commands, what the engine may not touch, and how long a function may be.
//!
//! The checks read `src/` as text (rustfmt's layout: a function's closing
//! brace at its own indentation). A module's own tests (`#[cfg(test)]` to
//! the end of the file) are left out: they may reach further than the code.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The longest a function may be, in lines, outside the pair kernel.
const MAX_FUNCTION_LINES: usize = 120;
/// The pair kernel, exempt from the length rule: its walk over chunks of
/// eight lanes is one pipeline that reads best whole (ARCHITECTURE.md).
const KERNEL_DIR: &str = "src/engine/forces/";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under the crate root's directory `dir`, sorted.
fn rust_files(dir: &str) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("the directory is readable") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(&root().join(dir), &mut files);
    files.sort();
    files
}

/// Every `.rs` file under `src/`, with its path relative to the crate root
/// and its text up to its test module.
fn sources() -> Vec<(String, String)> {
    rust_files("src")
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).expect("source is readable");
            let code = match text.find("#[cfg(test)]") {
                Some(k) => text[..k].to_string(),
                None => text,
            };
            (relative(&path), code)
        })
        .collect()
}

/// A path under the crate root, relative to it, with `/` between components.
fn relative(path: &Path) -> String {
    path.strip_prefix(root())
        .expect("under the root")
        .to_string_lossy()
        .replace('\\', "/")
}

/// The top-level module a source file belongs to (`src/engine/sim/mod.rs` →
/// `engine`, `src/snapshot.rs` → `snapshot`).
fn module_of(rel: &str) -> String {
    let inner = rel.strip_prefix("src/").expect("under src");
    let first = inner.split('/').next().expect("a component");
    first.trim_end_matches(".rs").to_string()
}

/// The code of a source without its comments (line comments and doc
/// comments; the sources have no block comments that matter here).
fn without_comments(code: &str) -> String {
    code.lines()
        .map(|l| match l.find("//") {
            // Not inside a string literal that holds "//" (URLs in messages).
            Some(k) if l[..k].matches('"').count() % 2 == 0 => &l[..k],
            _ => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The lines of a function whose signature is at line `start`: to the line
/// that closes it at the same indentation.
fn function_length(lines: &[&str], start: usize, indent: usize) -> usize {
    let close = format!("{}}}", " ".repeat(indent));
    lines[start..]
        .iter()
        .position(|l| l.trim_end() == close)
        .map_or(lines.len() - start, |k| k + 1)
}

/// Every function of the crate: (length, file, name, line).
fn functions() -> Vec<(usize, String, String, usize)> {
    let mut out = Vec::new();
    for (rel, code) in sources() {
        let lines: Vec<&str> = code.lines().collect();
        for (k, line) in lines.iter().enumerate() {
            let trimmed = line.trim_start();
            let indent = line.len() - trimmed.len();
            let signature = ["pub(crate) ", "pub(super) ", "pub ", "const ", "unsafe "]
                .iter()
                .fold(trimmed, |t, prefix| t.strip_prefix(prefix).unwrap_or(t));
            let Some(rest) = signature.strip_prefix("fn ") else {
                continue;
            };
            if line.trim_end().ends_with(';') {
                continue; // a trait's declaration
            }
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            out.push((function_length(&lines, k, indent), rel.clone(), name, k + 1));
        }
    }
    out.sort_by_key(|f| std::cmp::Reverse(f.0));
    out
}

#[test]
fn no_function_outside_the_pair_kernel_is_over_120_lines() {
    let all = functions();
    assert!(all.len() > 500, "the scan found {} functions", all.len());
    let long: Vec<String> = all
        .iter()
        .filter(|(n, file, _, _)| *n > MAX_FUNCTION_LINES && !file.starts_with(KERNEL_DIR))
        .map(|(n, file, name, line)| format!("{file}:{line} {name}: {n} lines"))
        .collect();
    assert!(
        long.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines (ARCHITECTURE.md, \"Invariants\"): split them\n{}",
        long.join("\n")
    );
}

#[test]
fn the_length_scan_measures_functions() {
    // The scan itself: a function of known length is measured as such.
    let code = "fn a() {\n    x();\n}\n\nimpl B {\n    pub fn c(&self) {\n        if y {\n        }\n    }\n}\n";
    let lines: Vec<&str> = code.lines().collect();
    assert_eq!(function_length(&lines, 0, 0), 3);
    assert_eq!(function_length(&lines, 5, 4), 4);
}

/// The dependency lines of ARCHITECTURE.md: `module → a, b, c   (comment)`.
fn allowed_dependencies() -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let start = text
        .find("dependencies point one way")
        .expect("ARCHITECTURE.md states the dependency rule");
    let block = &text[start..];
    let block = &block[block.find("```").expect("a code block") + 3..];
    let block = &block[..block.find("```").expect("its end")];
    let mut out = BTreeMap::new();
    for line in block.lines().filter(|l| l.contains('→')) {
        let (from, to) = line.split_once('→').expect("an arrow");
        let to = to.split('(').next().expect("targets");
        let targets = to
            .split(',')
            .map(|t| t.trim().split("::").next().expect("a name").to_string())
            .filter(|t| !t.is_empty() && t != "nothing else in the crate")
            .collect();
        out.insert(from.trim().to_string(), targets);
    }
    out
}

#[test]
fn dependencies_point_the_way_architecture_md_says() {
    let allowed = allowed_dependencies();
    assert!(
        allowed.contains_key("engine") && allowed.contains_key("cli"),
        "{allowed:?}"
    );
    let modules: BTreeSet<String> = sources()
        .iter()
        .map(|(rel, _)| module_of(rel))
        .filter(|m| m != "lib" && m != "main")
        .collect();
    let mut wrong = Vec::new();
    for (rel, code) in sources() {
        let from = module_of(&rel);
        if from == "lib" || from == "main" {
            continue;
        }
        let code = without_comments(&code);
        for to in &modules {
            if *to == from || !code.contains(&format!("crate::{to}")) {
                continue;
            }
            // A module absent from the list may depend on nothing (a leaf).
            let ok = allowed.get(&from).is_some_and(|set| set.contains(to));
            if !ok {
                wrong.push(format!("{rel}: {from} → {to}"));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "dependencies that ARCHITECTURE.md does not allow (fix the code or the line, truthfully):\n{}",
        wrong.join("\n")
    );
}

/// Files (relative paths) whose code contains any of `needles`.
fn files_containing(needles: &[&str]) -> BTreeSet<String> {
    sources()
        .into_iter()
        .filter(|(_, code)| {
            let code = without_comments(code);
            needles.iter().any(|n| code.contains(n))
        })
        .map(|(rel, _)| rel)
        .collect()
}

fn assert_only_in(what: &str, found: BTreeSet<String>, allowed: &[&str]) {
    let outside: Vec<&String> = found
        .iter()
        .filter(|f| !allowed.iter().any(|a| f.starts_with(a)))
        .collect();
    assert!(
        outside.is_empty(),
        "{what} outside {allowed:?} (ARCHITECTURE.md): {outside:?}"
    );
    assert!(
        !found.is_empty(),
        "the scan for {what} found nothing at all"
    );
}

#[test]
fn only_the_store_speaks_sql() {
    assert_only_in("rusqlite", files_containing(&["rusqlite"]), &["src/store/"]);
}

#[test]
fn only_the_cli_and_the_reporter_write_to_the_terminal() {
    assert_only_in(
        "printing",
        files_containing(&[
            "println!",
            "print!(",
            "io::stdout(",
            "io::stderr(",
            "outln!",
            "errln!",
        ]),
        &["src/cli/", "src/main.rs", "src/runner/report.rs"],
    );
}

#[test]
fn only_the_runner_spawns_threads() {
    assert_only_in(
        "threads",
        files_containing(&["thread::spawn", "thread::scope", "rayon::", "crossbeam"]),
        &["src/runner/"],
    );
}

#[test]
fn only_slurm_runs_commands() {
    assert_only_in(
        "std::process::Command",
        files_containing(&["Command::new("]),
        &["src/slurm/"],
    );
}

#[test]
fn unsafe_code_is_only_in_the_lanes_the_kernel_and_the_cpu_clock() {
    assert_only_in(
        "unsafe",
        files_containing(&["unsafe "]),
        &[
            "src/engine/lanes/",
            "src/engine/forces/",
            "src/engine/integrate.rs",
            "src/runner/worker.rs",
        ],
    );
}

#[test]
fn the_engine_touches_no_io_clock_threads_environment_or_sql() {
    let found: Vec<String> = sources()
        .into_iter()
        .filter(|(rel, _)| rel.starts_with("src/engine/"))
        .flat_map(|(rel, code)| {
            let code = without_comments(&code);
            [
                "std::fs",
                "std::io",
                "std::net",
                "std::thread",
                "std::time",
                "std::env",
                "std::process",
                "rusqlite",
                "rayon",
                "clap",
            ]
            .iter()
            .filter(|n| code.contains(*n))
            .map(|n| format!("{rel}: {n}"))
            .collect::<Vec<_>>()
        })
        .collect();
    assert!(found.is_empty(), "the engine reaches out: {found:?}");
}

// The tests themselves: one binary (tests/tests.rs), whose tests run as
// threads of one process.

/// Every `.rs` file under `tests/` is a module of `tests/tests.rs`, declared
/// by its parent (`tests/tests.rs` for a file or directory right under
/// `tests/`, else its directory's `mod.rs`), and Cargo.toml builds that one
/// test binary: a file nobody declares would never run, a second `[[test]]`
/// would link the library and its dependencies once more.
#[test]
fn every_file_under_tests_is_a_module_of_the_one_test_binary() {
    let manifest = std::fs::read_to_string(root().join("Cargo.toml")).expect("Cargo.toml");
    assert!(
        manifest.contains("\nautotests = false\n")
            && manifest.matches("[[test]]").count() == 1
            && manifest.contains("path = \"tests/tests.rs\""),
        "Cargo.toml builds one test binary, tests/tests.rs (autotests = false, one [[test]])"
    );
    let files = rust_files("tests");
    assert!(files.len() > 30, "the scan found {} files", files.len());
    let mut undeclared = Vec::new();
    for path in &files {
        let rel = relative(path);
        if rel == "tests/tests.rs" {
            continue;
        }
        let dir = path.parent().expect("a directory");
        let (name, parent) = if path.file_name().is_some_and(|f| f == "mod.rs") {
            (
                dir.file_name().expect("a name"),
                dir.parent().expect("a parent"),
            )
        } else {
            (path.file_stem().expect("a name"), dir)
        };
        let declaring = if parent == root().join("tests") {
            parent.join("tests.rs")
        } else {
            parent.join("mod.rs")
        };
        let text = std::fs::read_to_string(&declaring).unwrap_or_default();
        let name = name.to_string_lossy();
        let declared = text.lines().any(|l| {
            let l = l.trim();
            l == format!("mod {name};") || l == format!("pub mod {name};")
        });
        if !declared {
            undeclared.push(format!(
                "{rel} (no `mod {name};` in {})",
                relative(&declaring)
            ));
        }
    }
    assert!(
        undeclared.is_empty(),
        "test files outside the one test binary: declare each in its parent module\n{}",
        undeclared.join("\n")
    );
}

/// What a test may not change of its process, since the others run in it
/// too: (a call, what it changes). A test that needs one changed runs the
/// `sweep` binary with it (`Command::env`, `--backend`), as a child.
const PROCESS_STATE: &[(&str, &str)] = &[
    ("env::set_var(", "the environment"),
    ("env::remove_var(", "the environment"),
    ("set_current_dir(", "the working directory"),
    (
        "Backend::prefer(",
        "the kernel backend of every new simulation",
    ),
    (
        "cli::run(",
        "the kernel backend of every new simulation (--backend)",
    ),
    ("stop_on_signal(", "the handlers of SIGINT and SIGTERM"),
    ("set_handler(", "the handlers of SIGINT and SIGTERM"),
    ("libc::signal(", "a signal's handler"),
    ("libc::sigaction(", "a signal's handler"),
    ("build_global(", "rayon's global pool"),
];

#[test]
fn the_tests_leave_the_state_of_their_process_alone() {
    let mut found = Vec::new();
    let mut scanned = 0;
    for path in rust_files("tests") {
        let rel = relative(&path);
        if rel == "tests/house.rs" {
            continue; // this file names the calls
        }
        scanned += 1;
        let code = without_comments(&std::fs::read_to_string(&path).expect("readable"));
        for (call, what) in PROCESS_STATE {
            if code.contains(call) {
                found.push(format!("{rel}: {call} changes {what}"));
            }
        }
    }
    assert!(scanned > 30, "the scan read {scanned} files");
    assert!(
        found.is_empty(),
        "the tests run as threads of one process (tests/tests.rs); these change it for all of them \
         (pass the value explicitly, or run the binary as a child process):\n{}",
        found.join("\n")
    );
}

// The commands the README and the chapters under docs/ quote, parsed by the
// program's own command line.

/// The fenced code blocks whose lines are commands: no info string or a
/// shell's. Usage synopses (`[--db PATH]`, `a|b`) and program output are in
/// ```` ```text ```` blocks, data in ```` ```json ```` and the like: skipped.
const SHELL_BLOCKS: &[&str] = &["", "sh", "bash", "shell", "console"];

/// `cargo run --release -- ARGS` in the docs is `sweep ARGS`.
const CARGO_RUN: &str = "cargo run --release --";

/// README.md and every `docs/*.md`, relative to the crate root.
fn doc_files() -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(root().join("docs"))
        .expect("docs is readable")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .map(|p| format!("docs/{}", p.file_name().expect("a name").to_string_lossy()))
        .collect();
    files.sort();
    files.insert(0, "README.md".into());
    files
}

/// The words of one shell command, or `None` while a quote or a trailing
/// backslash asks for the next line. Simple quotes as sh reads them ('…'
/// literal, "…" with \" and \\), a `#` at the start of a word ends the line,
/// and the command ends at the first `|`, `>`, `<`, `&` or `;` outside quotes
/// (with a file-descriptor number before a redirection: `2>&1`).
fn shell_words(text: &str) -> Option<Vec<String>> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\'' => {
                in_word = true;
                loop {
                    match chars.next()? {
                        '\'' => break,
                        q => word.push(q),
                    }
                }
            }
            '"' => {
                in_word = true;
                loop {
                    match chars.next()? {
                        '"' => break,
                        '\\' if matches!(chars.peek(), Some('"' | '\\')) => {
                            word.push(chars.next()?);
                        }
                        q => word.push(q),
                    }
                }
            }
            '\\' => match chars.next()? {
                '\n' => {}
                escaped => {
                    in_word = true;
                    word.push(escaped);
                }
            },
            '#' if !in_word => break,
            '|' | '>' | '<' | '&' | ';' => {
                if c == '>' && in_word && word.chars().all(|d| d.is_ascii_digit()) {
                    in_word = false;
                    word.clear();
                }
                break;
            }
            c if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            c => {
                in_word = true;
                word.push(c);
            }
        }
    }
    if in_word {
        words.push(word);
    }
    Some(words)
}

/// Every `sweep …` command (and `cargo run --release -- …`, as `sweep …`)
/// quoted in a shell block of a Markdown text, after an optional `$ `
/// prompt: its 1-based line and its words, the program's name first. A
/// command continues onto the next lines while a quote is open or a line
/// ends with a backslash.
fn quoted_commands(file: &str, markdown: &str) -> Vec<(usize, Vec<String>)> {
    let lines: Vec<&str> = markdown.lines().collect();
    let mut found = Vec::new();
    let mut block: Option<&str> = None;
    let mut k = 0;
    while k < lines.len() {
        let line = lines[k].trim();
        k += 1;
        if let Some(info) = line.strip_prefix("```") {
            block = match block {
                Some(_) => None,
                None => Some(info.split_whitespace().next().unwrap_or("")),
            };
            continue;
        }
        if !block.is_some_and(|b| SHELL_BLOCKS.contains(&b)) {
            continue;
        }
        let command = line.strip_prefix("$ ").unwrap_or(line);
        let args = if let Some(rest) = command.strip_prefix(CARGO_RUN) {
            rest
        } else if let Some(rest) = command.strip_prefix("sweep") {
            rest
        } else {
            continue;
        };
        if !(args.is_empty() || args.starts_with(char::is_whitespace)) {
            continue; // `sweeps/…`, `sweep-head`: not the program
        }
        let start = k;
        let mut text = format!("sweep{args}");
        let words = loop {
            if let Some(words) = shell_words(&text) {
                break words;
            }
            match lines.get(k) {
                Some(next) if !next.trim_start().starts_with("```") => {
                    text.push('\n');
                    text.push_str(next);
                    k += 1;
                }
                _ => panic!("{file}:{start}: a quote opened in `{text}` is never closed"),
            }
        };
        found.push((start, words));
    }
    found
}

#[test]
fn the_docs_scan_reads_commands_as_a_shell_would() {
    let doc = "```sh\n$ sweep run sweeps/a.json --db 'x y.sqlite'  # it's a comment\n\
               cargo run --release -- status 2>&1 | head\nsweeps/a.json\n\
               sweep query \"SELECT 1\n  AS \\\"one\\\"\" --format csv > out.csv\n\
               sweep plot \\\n  --out figs && ls\n```\n\
               ```text\nsweep plan SPEC [--db PATH]\n```\n\
               ```json\n{\"sweep\": 1}\n```\n";
    let found = quoted_commands("test.md", doc);
    let want: Vec<(usize, Vec<&str>)> = vec![
        (
            2,
            vec!["sweep", "run", "sweeps/a.json", "--db", "x y.sqlite"],
        ),
        (3, vec!["sweep", "status"]),
        (
            5,
            vec![
                "sweep",
                "query",
                "SELECT 1\n  AS \"one\"",
                "--format",
                "csv",
            ],
        ),
        (7, vec!["sweep", "plot", "--out", "figs"]),
    ];
    let got: Vec<(usize, Vec<&str>)> = found
        .iter()
        .map(|(line, words)| (*line, words.iter().map(String::as_str).collect()))
        .collect();
    assert_eq!(got, want);
}

#[test]
fn every_command_the_docs_quote_parses() {
    use clap::Parser;
    let mut checked = 0;
    let mut wrong = Vec::new();
    for file in doc_files() {
        let text = std::fs::read_to_string(root().join(&file)).expect("doc is readable");
        for (line, words) in quoted_commands(&file, &text) {
            checked += 1;
            if let Err(e) = sweep::cli::Cli::try_parse_from(&words) {
                use clap::error::ErrorKind;
                if !matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                    wrong.push(format!("{file}:{line}: {}\n{e}", words.join(" ")));
                }
            }
        }
    }
    println!("checked {checked} quoted command lines");
    assert!(
        wrong.is_empty(),
        "commands quoted in the docs that `sweep` does not parse (fix the doc or the command; \
         a usage synopsis or an output goes in a ```text block):\n\n{}",
        wrong.join("\n")
    );
    assert!(
        checked >= 20,
        "the scan found only {checked} commands in the docs"
    );
}
