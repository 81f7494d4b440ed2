//! The mutation engine of the fuzz tests (shared by `crates/rail/tests/fuzz_loaders.rs` and
//! the program's `tests/fuzz_scenarios.rs`): structured inputs (number literals replaced by
//! hostile values) and byte mutations of a corpus of seed files, run with proptest's runner
//! from a fixed seed.
#![allow(dead_code)]

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// Hostile values for a number literal, as RON reads them.
pub const HOSTILE: &[&str] = &[
    "0.0", "-0.0", "1e-320", "1e-30", "1e-9", "1e23", "1e30", "1e308", "-1e308", "-1.0", "NaN",
    "inf", "-inf", "2.9e6", "1e6", "5.0",
];

/// Byte ranges of the number literals of `text` (outside `//` comments and strings).
pub fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut in_str = false;
    while i < b.len() {
        let c = b[i];
        if in_str {
            if c == b'"' {
                in_str = false;
            }
            i += 1;
            continue;
        }
        if c == b'"' {
            in_str = true;
            i += 1;
            continue;
        }
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        let starts =
            c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(|d| d.is_ascii_digit()));
        let after_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !after_word {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || matches!(b[i], b'.' | b'e' | b'E')
                    || (matches!(b[i], b'-' | b'+') && matches!(b[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            out.push((s, i));
            continue;
        }
        i += 1;
    }
    out
}

/// One change to a seed.
#[derive(Debug, Clone)]
pub enum Mutation {
    /// Replace the k-th number literal (mod their count) by a value.
    Number(usize, String),
    /// Replace the byte at a position (mod the length).
    Byte(usize, u8),
    /// Insert a byte.
    Insert(usize, u8),
    /// Delete a byte.
    Delete(usize),
    /// Drop the line at a position.
    DropLine(usize),
    /// Double the line at a position.
    DoubleLine(usize),
    /// Cut the file at a position.
    Truncate(usize),
}

fn number_value() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => proptest::sample::select(HOSTILE).prop_map(str::to_string),
        1 => any::<f64>().prop_map(|v| format!("{v:e}")),
    ]
}

fn number_mutation() -> impl Strategy<Value = Mutation> {
    (any::<usize>(), number_value()).prop_map(|(k, v)| Mutation::Number(k, v))
}

fn byte_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Byte(i, b)),
        (
            any::<usize>(),
            proptest::sample::select(b"(),:[]\"0.-e\n\xff/".to_vec())
        )
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::DropLine),
        any::<usize>().prop_map(Mutation::DoubleLine),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn line_bounds(b: &[u8], i: usize) -> (usize, usize) {
    let s = b[..i]
        .iter()
        .rposition(|&c| c == b'\n')
        .map_or(0, |p| p + 1);
    let e = b[i..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(b.len(), |p| i + p + 1);
    (s, e)
}

/// `seed` with `muts` applied in turn.
pub fn mutate(seed: &str, muts: &[Mutation]) -> Vec<u8> {
    let mut b = seed.as_bytes().to_vec();
    for m in muts {
        if b.is_empty() {
            break;
        }
        let n = b.len();
        match m {
            Mutation::Number(k, v) => {
                let text = String::from_utf8_lossy(&b).into_owned();
                let nums = numbers(&text);
                if nums.is_empty() {
                    continue;
                }
                let (s, e) = nums[k % nums.len()];
                let mut t = text.as_bytes()[..s].to_vec();
                t.extend_from_slice(v.as_bytes());
                t.extend_from_slice(&text.as_bytes()[e..]);
                b = t;
            }
            Mutation::Byte(i, v) => b[i % n] = *v,
            Mutation::Insert(i, v) => b.insert(i % (n + 1), *v),
            Mutation::Delete(i) => {
                b.remove(i % n);
            }
            Mutation::DropLine(i) => {
                let (s, e) = line_bounds(&b, i % n);
                b.drain(s..e);
            }
            Mutation::DoubleLine(i) => {
                let (s, e) = line_bounds(&b, i % n);
                let line = b[s..e].to_vec();
                b.splice(s..s, line);
            }
            Mutation::Truncate(i) => b.truncate(i % n),
        }
    }
    b
}

/// Runs `target` on every seed as it is (each must be accepted by `accept`), then on `cases`
/// structured inputs (number replacements) and `cases` byte mutations of the seeds, from a
/// fixed seed. A panic anywhere fails the test.
pub fn fuzz(name: &str, corpus: &[(String, String)], cases: u32, target: &dyn Fn(&str, &[u8])) {
    for (file, text) in corpus {
        target(file, text.as_bytes());
    }
    for (kind, strategy) in [
        (
            "numbers",
            proptest::collection::vec(number_mutation(), 1..4).boxed(),
        ),
        (
            "bytes",
            proptest::collection::vec(byte_mutation(), 1..4).boxed(),
        ),
    ] {
        let config = Config {
            cases,
            failure_persistence: None,
            max_shrink_iters: 200,
            ..Config::default()
        };
        let rng = TestRng::deterministic_rng(RngAlgorithm::ChaCha);
        let mut runner = TestRunner::new_with_rng(config, rng);
        let result = runner.run(&(0..corpus.len(), strategy), |(k, muts)| {
            let (file, text) = &corpus[k];
            target(file, &mutate(text, &muts));
            Ok(())
        });
        if let Err(e) = result {
            panic!("{name} ({kind}): {e}");
        }
    }
}
