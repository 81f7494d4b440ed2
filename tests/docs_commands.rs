//! The README, the book under `docs/` and `models/topology.md` stay true: every command they
//! show runs as written, or is covered by a named test, or is listed here with the reason it is
//! not run; and every relative Markdown link in them points to a file that exists (and, into a
//! Markdown file, to a heading it has).
//!
//! The convention (stated for readers in `docs/README.md`, "Commands in these pages"):
//!
//! - A command is a line of a fenced block whose info string is `sh`, `bash` or `shell`, or a
//!   line starting with `$ ` in a `console` block. Lines ending in `\` continue on the next;
//!   an unquoted `#` starting a word begins a comment; blank and comment lines are skipped.
//!   Words are split as a POSIX shell splits them (single and double quotes, backslashes); a
//!   `*` in the last component of a path is expanded against the repository, sorted. Shell
//!   operators (pipes, redirections, `;`, `&&`, `$(...)`) are refused: a command is one program.
//! - Inline code in the text is not a command; but a code span that starts with `dycurv ` and
//!   names `--out` is a complete command and must be in a fenced block (a failure here).
//! - A command whose first word is `dycurv`, `target/release/dycurv` or
//!   `./target/release/dycurv`, or that starts `cargo run --release -- `, is the program: it is
//!   run with this test's build of it (`CARGO_BIN_EXE_dycurv`, the optimised test profile)
//!   with the repository root as working directory and `CI` set (no progress bars). Every
//!   argument that is `out` or starts with `out/` (also as `--out=out/...`) is moved under a
//!   scratch folder of its block, `$CARGO_TARGET_TMPDIR/docs-commands/<file>-L<line>/`, made
//!   afresh for each block; the commands of one block run in order and share it, so a block
//!   may plan a batch in `out/plan` and then run, inspect and merge it. A command must exit
//!   with 0. A command other than `--help` / `--version` must write under `out/`, so that
//!   nothing lands in the working tree. A command whose only `out/` argument is its `--out`
//!   folder and that appears again, word for word, is run once.
//! - A command of the program in [`COVERED`] is not run here: the named test function runs it
//!   (or the same command on a shorter input, as its reason says), and this test checks that
//!   the function exists in that file as a `#[test]` that is not ignored.
//! - A command matching a prefix in [`NOT_RUN`] (set-up scripts, benchmarks, the study
//!   examples, submission to a Slurm cluster) is not run by the suite, for the reason given.
//! - Any other command fails the test, naming its file and line. So does an entry of either
//!   list that no command in the docs uses any more.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::time::Instant;

/// Commands of the program that this test does not run, each with the test that runs it
/// (`file::function`) and why it is not run here: (command as written, test, why).
const COVERED: &[(&str, &str, &str)] = &[(
    "dycurv stability models/cooperrider-dytsi-table.ron --speeds 20,130m/s --nonlinear --speed-step 1m/s --out out/bifurcation",
    "tests/cooperrider_table.rs::the_continuation_follows_dytsis_limit_cycle",
    "needs the DYTSI peer's contact table beside the checkout (../shared) and runs 111 speeds \
     of 10 s on each branch (about 40 s); the test runs the same continuation from 130 to 120 m/s \
     and checks its limit cycle against DYTSI's",
), (
    "dycurv compare models/conventional-new-aar.ron --scenario models/scenarios/curve-entry-10deg.ron --out out/compare",
    "tests/compare.rs::cli_writes_compare_csv_with_the_issue_columns_and_sensible_rows",
    "seven solver runs of the 9 s entry (RK4 at 0.31 ms among them), about 2.5 s; the test runs \
     the same `dycurv compare` on the shortened entry tests/data/curve-entry-short.ron and \
     checks its tables, and tests/compare.rs checks the stiffness report",
)];

/// Commands the suite does not run: (prefix of the command as written, why).
const NOT_RUN: &[(&str, &str)] = &[
    (
        "scripts/run-main.sh",
        "the set-up itself: installs system packages, builds the release binary, runs the main job \
         (which this test runs)",
    ),
    (
        "scripts/test-all.sh",
        "runs this whole suite (it is CI's entry point, .ci/run)",
    ),
    (
        "bash scripts/slurm-test.sh",
        "starts a single-node Slurm cluster as root, installing slurm-wlm and munge; \
         scripts/test-all.sh runs it",
    ),
    (
        "cargo run --release --example ",
        "the three study examples take tens of seconds; scripts/test-all.sh runs each (debug build)",
    ),
    (
        "cargo bench ",
        "a benchmark: minutes of timing, not a check",
    ),
    (
        "DYCURV_RHS_CPU=",
        "a benchmark (cargo bench with the right-hand side's CPU timing)",
    ),
    (
        "dycurv batch slurm ",
        "submits to a Slurm cluster (sbatch); scripts/slurm-test.sh runs `dycurv batch slurm \
         --submit` on a single-node cluster",
    ),
];

/// The repository root (the package's manifest folder).
fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The Markdown files this test reads: the README, every `docs/*.md` and the topology file
/// format's walk-through `models/topology.md`, as paths relative to the root, sorted.
fn pages() -> Vec<String> {
    let mut docs: Vec<String> = std::fs::read_dir(root().join("docs"))
        .expect("docs/ exists")
        .map(|e| {
            e.expect("docs/ entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .filter(|n| n.ends_with(".md"))
        .map(|n| format!("docs/{n}"))
        .collect();
    docs.sort();
    assert!(!docs.is_empty(), "no docs/*.md");
    std::iter::once("README.md".to_string())
        .chain(docs)
        .chain(std::iter::once("models/topology.md".to_string()))
        .collect()
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// A command as the docs show it.
#[derive(Debug, Clone)]
struct DocCommand {
    file: String,
    /// Line (from 1) where the command starts.
    line: usize,
    /// Line of its block's opening fence: the commands of one block share a scratch folder.
    block: usize,
    /// The command with continuations joined, its comment removed and whitespace collapsed.
    text: String,
}

/// A page split into its fenced command blocks' commands and its text outside fences (each
/// line with its number; lines inside fences are blank there).
struct Page {
    commands: Vec<DocCommand>,
    prose: Vec<(usize, String)>,
    /// Heading lines outside fences, for the anchors.
    headings: Vec<String>,
}

fn parse_page(file: &str, text: &str) -> Page {
    let mut commands = Vec::new();
    let mut prose = Vec::new();
    let mut headings = Vec::new();
    // (opening line, info string, fence indentation) while inside a fenced block
    let mut fence: Option<(usize, String, usize)> = None;
    let mut pending: Option<(usize, String)> = None;
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let trimmed = raw.trim_start();
        let indent = raw.len() - trimmed.len();
        match &fence {
            None => {
                if let Some(info) = trimmed.strip_prefix("```") {
                    fence = Some((n, info.trim().to_string(), indent));
                    prose.push((n, String::new()));
                } else {
                    if trimmed.starts_with('#') && trimmed.trim_start_matches('#').starts_with(' ')
                    {
                        headings.push(trimmed.to_string());
                    }
                    prose.push((n, raw.to_string()));
                }
            }
            Some((open, info, fence_indent)) => {
                prose.push((n, String::new()));
                if trimmed.starts_with("```") && trimmed.trim_end() == "```" {
                    assert!(
                        pending.is_none(),
                        "{file}:{n}: the block ends inside a continued command"
                    );
                    fence = None;
                    continue;
                }
                let kind = info.split_whitespace().next().unwrap_or("");
                let shell = matches!(kind, "sh" | "bash" | "shell");
                if !shell && kind != "console" {
                    continue;
                }
                let body = if indent >= *fence_indent {
                    &raw[*fence_indent..]
                } else {
                    trimmed
                };
                let body = body.trim_end();
                let (start, part) = match pending.take() {
                    Some((start, so_far)) => (start, format!("{so_far} {}", body.trim())),
                    None => {
                        let line = if kind == "console" {
                            match body.strip_prefix("$ ") {
                                Some(c) => c,
                                None => continue,
                            }
                        } else {
                            body
                        };
                        let line = line.trim();
                        if line.is_empty() || line.starts_with('#') {
                            continue;
                        }
                        (n, line.to_string())
                    }
                };
                if let Some(head) = part.strip_suffix('\\') {
                    pending = Some((start, head.trim_end().to_string()));
                } else {
                    commands.push(DocCommand {
                        file: file.to_string(),
                        line: start,
                        block: *open,
                        text: part,
                    });
                }
            }
        }
    }
    assert!(fence.is_none(), "{file}: unterminated fenced block");
    Page {
        commands,
        prose,
        headings,
    }
}

/// Splits `line` into words as a POSIX shell does, without expansions: quotes and
/// backslashes; an unquoted `#` starting a word ends the line. Returns the words and the
/// command's text without its comment, whitespace collapsed; or why it is not one simple
/// command.
fn shell_words(line: &str) -> Result<(Vec<String>, String), String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut end = line.len();
    let mut chars = line.char_indices().peekable();
    while let Some((at, c)) = chars.next() {
        match c {
            '\'' => {
                in_word = true;
                loop {
                    match chars.next() {
                        Some((_, '\'')) => break,
                        Some((_, q)) => word.push(q),
                        None => return Err("an unterminated single quote".into()),
                    }
                }
            }
            '"' => {
                in_word = true;
                loop {
                    match chars.next() {
                        Some((_, '"')) => break,
                        Some((_, '\\')) => match chars.next() {
                            Some((_, e)) if matches!(e, '"' | '\\' | '$' | '`') => word.push(e),
                            Some((_, e)) => {
                                word.push('\\');
                                word.push(e);
                            }
                            None => return Err("an unterminated double quote".into()),
                        },
                        Some((_, '$' | '`')) => {
                            return Err("a shell expansion inside double quotes".into())
                        }
                        Some((_, q)) => word.push(q),
                        None => return Err("an unterminated double quote".into()),
                    }
                }
            }
            '\\' => {
                in_word = true;
                match chars.next() {
                    Some((_, e)) => word.push(e),
                    None => return Err("a trailing backslash".into()),
                }
            }
            '#' if !in_word => {
                end = at;
                break;
            }
            '|' | '&' | ';' | '<' | '>' | '$' | '`' | '(' | ')' => {
                return Err(format!("the shell operator {c:?}"));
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
    if words.is_empty() {
        return Err("no words".into());
    }
    let text = line[..end].split_whitespace().collect::<Vec<_>>().join(" ");
    Ok((words, text))
}

/// The program's arguments when `words` run dycurv itself, as written.
fn program_args(words: &[String]) -> Option<&[String]> {
    match words.first().map(String::as_str) {
        Some("dycurv" | "target/release/dycurv" | "./target/release/dycurv") => Some(&words[1..]),
        Some("cargo")
            if words.len() >= 4
                && words[1] == "run"
                && words[2] == "--release"
                && words[3] == "--" =>
        {
            Some(&words[4..])
        }
        _ => None,
    }
}

/// Expands one `*` pattern in the last component of `word` against the repository, sorted.
fn expand_glob(word: &str) -> Result<Vec<String>, String> {
    let (dir, name) = match word.rfind('/') {
        Some(k) => (&word[..k], &word[k + 1..]),
        None => ("", word),
    };
    if dir.contains('*') {
        return Err(format!("{word}: `*` only in the last component of a path"));
    }
    let parts: Vec<&str> = name.split('*').collect();
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    let matches_name = |n: &str| {
        if n.len() < first.len() + last.len() || !n.starts_with(first) || !n.ends_with(last) {
            return false;
        }
        let mut rest = &n[first.len()..n.len() - last.len()];
        for mid in &parts[1..parts.len() - 1] {
            match rest.find(mid) {
                Some(k) => rest = &rest[k + mid.len()..],
                None => return false,
            }
        }
        true
    };
    let listing = std::fs::read_dir(root().join(if dir.is_empty() { "." } else { dir }))
        .map_err(|e| format!("{word}: {e}"))?;
    let mut found: Vec<String> = listing
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.') && matches_name(n))
        .map(|n| {
            if dir.is_empty() {
                n
            } else {
                format!("{dir}/{n}")
            }
        })
        .collect();
    found.sort();
    if found.is_empty() {
        return Err(format!("{word} matches no file"));
    }
    Ok(found)
}

/// The program's arguments as they are run: `out/...` moved under `scratch`, globs expanded.
/// Also says whether any argument was moved, and whether the only one was `--out`'s value.
fn rewrite(args: &[String], scratch: &Path) -> Result<(Vec<String>, bool, bool), String> {
    let under = |p: &str| -> Option<String> {
        (p == "out" || p.starts_with("out/")).then(|| scratch.join(p).to_string_lossy().into())
    };
    let mut out = Vec::new();
    let (mut moved, mut only_out_flag) = (false, true);
    let mut previous = "";
    for a in args {
        if let Some(v) = a.strip_prefix("--out=") {
            if let Some(m) = under(v) {
                out.push(format!("--out={m}"));
                moved = true;
                previous = a;
                continue;
            }
        }
        if let Some(m) = under(a) {
            moved = true;
            if previous != "--out" {
                only_out_flag = false;
            }
            out.push(m);
        } else if a.contains('*') {
            out.extend(expand_glob(a)?);
        } else {
            out.push(a.clone());
        }
        previous = a;
    }
    Ok((out, moved, moved && only_out_flag))
}

/// Checks that `spec` (`tests/FILE.rs::function`) names a `#[test]` function in that file
/// that is not ignored; returns why not.
fn check_named_test(spec: &str) -> Result<(), String> {
    let (file, function) = spec
        .split_once("::")
        .ok_or_else(|| format!("{spec}: not FILE::FUNCTION"))?;
    let source = std::fs::read_to_string(root().join(file)).map_err(|e| format!("{file}: {e}"))?;
    let lines: Vec<&str> = source.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.trim_start().starts_with(&format!("fn {function}(")))
        .ok_or_else(|| format!("{file} has no function {function}"))?;
    // its attributes: the lines above it up to the previous blank or code line
    let mut k = at;
    let (mut test, mut ignored) = (false, false);
    while k > 0 {
        k -= 1;
        let l = lines[k].trim();
        if l.starts_with("#[test]") {
            test = true;
        } else if l.starts_with("#[ignore") {
            ignored = true;
        } else if !(l.starts_with("#[") || l.starts_with("///") || l.starts_with("//")) {
            break;
        }
    }
    if !test {
        return Err(format!("{file}::{function} is not a #[test]"));
    }
    if ignored {
        return Err(format!(
            "{file}::{function} is ignored: it covers nothing in the suite"
        ));
    }
    Ok(())
}

/// What to do with one command.
enum Plan {
    /// Run it (the block's scratch folder, the arguments as run, dedup key if it only writes
    /// its own `--out` folder).
    Run {
        args: Vec<String>,
        scratch: PathBuf,
        key: Option<String>,
        /// It reads what an earlier command of its block wrote (an `out/` argument other than
        /// its `--out`): its block is then run whole, never shortened by the dedup.
        reads_out: bool,
    },
    Covered(&'static str),
    NotRun(&'static str),
}

fn scratch_of(c: &DocCommand) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("docs-commands")
        .join(format!("{}-L{}", c.file.replace(['/', '.'], "_"), c.block))
}

fn plan(
    c: &DocCommand,
    covered_used: &mut [bool],
    not_run_used: &mut [bool],
) -> Result<Plan, String> {
    let (words, text) = shell_words(&c.text)?;
    if let Some(k) = NOT_RUN.iter().position(|(p, _)| text.starts_with(p)) {
        not_run_used[k] = true;
        return Ok(Plan::NotRun(NOT_RUN[k].1));
    }
    let Some(args) = program_args(&words) else {
        return Err(format!(
            "`{text}` is not dycurv, and neither covered nor listed as not run in \
             tests/docs_commands.rs"
        ));
    };
    if let Some(k) = COVERED.iter().position(|(cmd, _, _)| *cmd == text) {
        covered_used[k] = true;
        check_named_test(COVERED[k].1)?;
        return Ok(Plan::Covered(COVERED[k].1));
    }
    let scratch = scratch_of(c);
    let (args, moved, only_out) = rewrite(args, &scratch)?;
    let informational = args
        .iter()
        .any(|a| matches!(a.as_str(), "--help" | "-h" | "--version" | "-V" | "help"));
    if !moved && !informational {
        return Err(format!(
            "`{text}` writes no folder under out/ (give it `--out out/NAME`): run as written it \
             would write into the working tree"
        ));
    }
    Ok(Plan::Run {
        args,
        scratch,
        key: only_out.then_some(text),
        reads_out: moved && !only_out,
    })
}

/// The code spans of a page's prose, each with the line it starts on (spans may cross lines
/// within a paragraph).
fn code_spans(prose: &[(usize, String)]) -> Vec<(usize, String)> {
    let mut spans = Vec::new();
    let mut open: Option<(usize, String)> = None;
    for (n, line) in prose {
        if line.trim().is_empty() {
            open = None; // a span does not cross a paragraph
            continue;
        }
        for (k, part) in line.split('`').enumerate() {
            if k > 0 {
                open = match open.take() {
                    Some((start, s)) => {
                        spans.push((start, s));
                        None
                    }
                    None => Some((*n, String::new())),
                };
            }
            if let Some((_, s)) = open.as_mut() {
                s.push_str(part);
            }
        }
        if let Some((_, s)) = open.as_mut() {
            s.push(' ');
        }
    }
    spans
}

/// The GitHub anchor of a heading line (`## Text`): lower case, letters, digits, `-` and `_`
/// kept, spaces to `-`, everything else dropped; repeats get `-1`, `-2`, ...
fn anchors(headings: &[String]) -> Vec<String> {
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut out = Vec::new();
    for h in headings {
        let text = h.trim_start_matches('#').trim();
        let slug: String = text
            .to_lowercase()
            .chars()
            .filter(|c| c.is_alphanumeric() || matches!(c, '-' | '_' | ' '))
            .map(|c| if c == ' ' { '-' } else { c })
            .collect();
        let count = seen.entry(slug.clone()).or_insert(0);
        out.push(if *count == 0 {
            slug.clone()
        } else {
            format!("{slug}-{count}")
        });
        *count += 1;
    }
    out
}

/// The headings of a Markdown file outside its fenced blocks.
fn headings_of(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    parse_page(&path.to_string_lossy(), &text).headings
}

/// Relative links `[text](target)` (and images) in prose, outside code spans: (line, target).
fn links(prose: &[(usize, String)]) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    for (n, line) in prose {
        // drop code spans on the line (a span crossing lines has no links worth checking)
        let plain: String = line
            .split('`')
            .enumerate()
            .filter(|(k, _)| k % 2 == 0)
            .map(|(_, s)| s)
            .collect::<Vec<_>>()
            .join(" ");
        let mut rest = plain.as_str();
        while let Some(k) = rest.find("](") {
            let after = &rest[k + 2..];
            let Some(close) = after.find(')') else { break };
            let target = after[..close].split_whitespace().next().unwrap_or("");
            found.push((*n, target.to_string()));
            rest = &after[close..];
        }
    }
    found
}

#[test]
fn every_command_in_the_docs_runs_or_is_covered() {
    let mut commands = Vec::new();
    let mut failures = Vec::new();
    for file in pages() {
        let page = parse_page(&file, &read(&file));
        commands.extend(page.commands);
        for (n, span) in code_spans(&page.prose) {
            let words: Vec<&str> = span.split_whitespace().collect();
            let program = matches!(
                words.first(),
                Some(&("dycurv" | "target/release/dycurv" | "./target/release/dycurv"))
            );
            if program && words.len() > 1 && words.iter().any(|w| w.starts_with("--out")) {
                failures.push(format!(
                    "{file}:{n}: `{span}` is a complete command in the text: put it in a ```sh \
                     block, where it is run"
                ));
            }
        }
    }
    assert!(!commands.is_empty(), "no commands found in the docs");

    // plan every command; blocks keep their order
    let (mut covered_used, mut not_run_used) =
        (vec![false; COVERED.len()], vec![false; NOT_RUN.len()]);
    let plans: Vec<(&DocCommand, Result<Plan, String>)> = commands
        .iter()
        .map(|c| (c, plan(c, &mut covered_used, &mut not_run_used)))
        .collect();
    // blocks whose commands build on each other (a plan, then its shards) run whole
    let chained: Vec<(String, usize)> = plans
        .iter()
        .filter(|(_, p)| {
            matches!(
                p,
                Ok(Plan::Run {
                    reads_out: true,
                    ..
                })
            )
        })
        .map(|(c, _)| (c.file.clone(), c.block))
        .collect();
    let mut blocks: Vec<Vec<(DocCommand, Vec<String>, PathBuf)>> = Vec::new();
    let mut seen: HashMap<String, String> = HashMap::new();
    let (mut covered, mut not_run, mut duplicates) = (0, 0, 0);
    let mut last_block: Option<(String, usize)> = None;
    for (c, p) in plans {
        match p {
            Err(why) => failures.push(format!("{}:{}: {why}", c.file, c.line)),
            Ok(Plan::Covered(test)) => {
                covered += 1;
                println!("{}:{}: covered by {test}", c.file, c.line);
            }
            Ok(Plan::NotRun(why)) => {
                not_run += 1;
                println!("{}:{}: not run: {why}", c.file, c.line);
            }
            Ok(Plan::Run {
                args, scratch, key, ..
            }) => {
                let id = (c.file.clone(), c.block);
                if let Some(key) = key.filter(|_| !chained.contains(&id)) {
                    if let Some(first) = seen.get(&key) {
                        duplicates += 1;
                        println!("{}:{}: the same command as {first}", c.file, c.line);
                        continue;
                    }
                    seen.insert(key, format!("{}:{}", c.file, c.line));
                }
                if last_block.as_ref() != Some(&id) {
                    blocks.push(Vec::new());
                    last_block = Some(id);
                }
                blocks.last_mut().unwrap().push((c.clone(), args, scratch));
            }
        }
    }
    for (k, used) in covered_used.iter().enumerate() {
        if !used {
            failures.push(format!(
                "tests/docs_commands.rs: COVERED lists `{}`, which no page shows any more",
                COVERED[k].0
            ));
        }
    }
    for (k, used) in not_run_used.iter().enumerate() {
        if !used {
            failures.push(format!(
                "tests/docs_commands.rs: NOT_RUN lists `{}`, which no page shows any more",
                NOT_RUN[k].0
            ));
        }
    }

    // run the blocks, two at a time (the machine has two cores), each block's commands in order
    let ran = blocks.iter().map(Vec::len).sum::<usize>();
    let queue = Mutex::new(blocks.into_iter().rev().collect::<Vec<_>>());
    let results = Mutex::new(Vec::new());
    let start = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let Some(block) = queue.lock().unwrap().pop() else {
                    break;
                };
                if let Some((_, _, scratch)) = block.first() {
                    let _ = std::fs::remove_dir_all(scratch);
                    std::fs::create_dir_all(scratch).unwrap();
                }
                for (c, args, _) in block {
                    let t = Instant::now();
                    let o = Command::new(env!("CARGO_BIN_EXE_dycurv"))
                        .args(&args)
                        .current_dir(root())
                        .env("CI", "true")
                        .output()
                        .expect("the dycurv binary runs");
                    let secs = t.elapsed().as_secs_f64();
                    let failed = (!o.status.success()).then(|| {
                        let err = String::from_utf8_lossy(&o.stderr);
                        let tail: Vec<&str> = err.lines().rev().take(15).collect();
                        format!(
                            "{}:{}: `{}` exited with {:?}:\n{}",
                            c.file,
                            c.line,
                            c.text,
                            o.status.code(),
                            tail.into_iter().rev().collect::<Vec<_>>().join("\n")
                        )
                    });
                    let stop = failed.is_some();
                    results.lock().unwrap().push((c, secs, failed));
                    if stop {
                        break; // the rest of the block may depend on this command
                    }
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by(|a, b| (&a.0.file, a.0.line).cmp(&(&b.0.file, b.0.line)));
    for (c, secs, failed) in results {
        println!("{}:{}: ran in {secs:.2} s: {}", c.file, c.line, c.text);
        failures.extend(failed);
    }
    println!(
        "{} commands in the docs: {ran} run ({:.1} s of wall time), {duplicates} the same as one \
         run, {covered} covered by named tests, {not_run} not run by the suite",
        commands.len(),
        start.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn every_relative_link_in_the_docs_points_to_a_file() {
    let mut failures = Vec::new();
    let mut checked = 0;
    for file in pages() {
        let page = parse_page(&file, &read(&file));
        let dir = root().join(&file).parent().unwrap().to_path_buf();
        for (n, target) in links(&page.prose) {
            if target.is_empty()
                || target.starts_with("http://")
                || target.starts_with("https://")
                || target.starts_with("mailto:")
            {
                continue;
            }
            checked += 1;
            let (path, anchor) = match target.split_once('#') {
                Some((p, a)) => (p, Some(a)),
                None => (target.as_str(), None),
            };
            let resolved = if path.is_empty() {
                root().join(&file)
            } else {
                dir.join(path)
            };
            if !resolved.exists() {
                failures.push(format!("{file}:{n}: ({target}): {path} does not exist"));
                continue;
            }
            if let Some(anchor) = anchor {
                if resolved.extension().is_some_and(|e| e == "md")
                    && !anchors(&headings_of(&resolved)).iter().any(|a| a == anchor)
                {
                    failures.push(format!(
                        "{file}:{n}: ({target}): {} has no heading #{anchor}",
                        if path.is_empty() { &file } else { path }
                    ));
                }
            }
        }
    }
    assert!(checked > 0, "no relative links found");
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn commands_are_split_and_rewritten_as_a_shell_would() {
    let (words, text) = shell_words(
        "dycurv run m.ron --set 'a=B(c: 1.0, d: 2)' --out out/x   # a comment (with parentheses)",
    )
    .unwrap();
    assert_eq!(
        words,
        [
            "dycurv",
            "run",
            "m.ron",
            "--set",
            "a=B(c: 1.0, d: 2)",
            "--out",
            "out/x"
        ]
    );
    assert_eq!(
        text,
        "dycurv run m.ron --set 'a=B(c: 1.0, d: 2)' --out out/x"
    );
    assert!(shell_words("dycurv run m.ron | tee log").is_err());
    assert!(shell_words("dycurv run m.ron > log").is_err());
    assert!(shell_words("dycurv run 'unterminated").is_err());
    let scratch = Path::new("/scratch");
    let (args, moved, only_out) = rewrite(
        &["batch", "run", "out/plan", "--shard", "1/2"].map(String::from),
        scratch,
    )
    .unwrap();
    assert_eq!(
        args,
        ["batch", "run", "/scratch/out/plan", "--shard", "1/2"]
    );
    assert!(moved && !only_out);
    let (args, _, only_out) = rewrite(
        &["batch", "models/*-new-aar.ron", "--out", "out/b"].map(String::from),
        scratch,
    )
    .unwrap();
    assert!(only_out);
    assert!(
        args.contains(&"models/conventional-new-aar.ron".to_string()),
        "{args:?}"
    );
    assert!(!args.iter().any(|a| a.contains('*')), "{args:?}");
    assert_eq!(
        anchors(&[
            "## Parameter variation (`--set`, `--vary`)".into(),
            "# A".into(),
            "## A".into()
        ]),
        ["parameter-variation---set---vary", "a", "a-1"]
    );
    // a block's continued command and a console block's prompt
    let page = parse_page(
        "x.md",
        "```sh\ndycurv run a \\\n    --out out/a # c\n```\n```console\n$ dycurv --help\nUsage\n```\n",
    );
    let texts: Vec<&str> = page.commands.iter().map(|c| c.text.as_str()).collect();
    assert_eq!(texts, ["dycurv run a --out out/a # c", "dycurv --help"]);
    assert_eq!((page.commands[0].line, page.commands[1].line), (2, 6));
}
