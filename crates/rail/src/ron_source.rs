//! Where a field of a RON file is written: the line of a field path (`elements[3].to.body`)
//! and the field path at a line and column, found by scanning the file's text once.
//!
//! RON deserialisation keeps no positions once a value is read, while the checks that follow
//! (a vehicle's expansion) name a field by its path in the file. [`SourceMap`] reads the
//! text's structure (records, tuples, lists, maps; comments and strings skipped) without the
//! file's types and records where every value is written, so that an error naming a field can
//! say its line, and a syntax error at a position can say its field. It is tolerant: text that
//! does not read as RON gives a partial map, never a failure.
//!
//! Paths are spelt as the checks spell them: a record's field `name` under `p` is `p.name`, a
//! list's or a tuple's entry `p[i]` (a tuple's entry may also be asked for as `p.i`), a map's
//! entry `p.key` (the key without its quotes); a variant's name is not part of a path, and a
//! group of parentheses with a single unnamed value in it (a newtype variant written
//! `Element(SpringDamper(...))`, `Some(...)`) has the path of its value.
//!
//! [`unwrap_double_parens`] makes the newtype variants of a file read alike in both spellings
//! under RON's `UNWRAP_VARIANT_NEWTYPES` extension (`Polach((k_a: 1.0, ...))` and
//! `Polach(k_a: 1.0, ...)`, `Some((a, b))` and `Some(a, b)`).

use std::collections::HashMap;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Open(char),
    Close(char),
    Comma,
    Colon,
    Ident,
    Str,
    Atom,
}

#[derive(Debug, Clone)]
struct Token {
    kind: Kind,
    /// Byte offsets of the token in the text.
    start: usize,
    end: usize,
    /// Line and column (from 1, the column in characters) of its first character.
    line: usize,
    col: usize,
    /// Line and column of its last character.
    end_line: usize,
    end_col: usize,
}

/// Splits `text` into tokens, skipping white space and comments.
fn tokens(text: &str) -> Vec<Token> {
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    let mut out = Vec::new();
    let (mut i, mut line, mut col) = (0, 1, 1);
    // position (line, col) of chars[k], advancing from chars[i]
    let advance = |from: usize, to: usize, line: &mut usize, col: &mut usize| {
        for &(_, c) in &chars[from..to] {
            if c == '\n' {
                *line += 1;
                *col = 1;
            } else {
                *col += 1;
            }
        }
    };
    let byte = |k: usize| chars.get(k).map_or(text.len(), |c| c.0);
    while i < chars.len() {
        let c = chars[i].1;
        let next = chars.get(i + 1).map(|c| c.1);
        let start = i;
        let kind;
        if c.is_whitespace() {
            advance(i, i + 1, &mut line, &mut col);
            i += 1;
            continue;
        } else if c == '/' && next == Some('/') {
            let mut k = i;
            while k < chars.len() && chars[k].1 != '\n' {
                k += 1;
            }
            advance(i, k, &mut line, &mut col);
            i = k;
            continue;
        } else if c == '/' && next == Some('*') {
            // block comments nest in RON
            let (mut k, mut depth) = (i + 2, 1);
            while k < chars.len() && depth > 0 {
                match (chars[k].1, chars.get(k + 1).map(|c| c.1)) {
                    ('/', Some('*')) => {
                        depth += 1;
                        k += 2;
                    }
                    ('*', Some('/')) => {
                        depth -= 1;
                        k += 2;
                    }
                    _ => k += 1,
                }
            }
            let k = k.min(chars.len());
            advance(i, k, &mut line, &mut col);
            i = k;
            continue;
        } else if let Some(k) = string_end(&chars, i) {
            kind = Kind::Str;
            i = k;
        } else if "([{".contains(c) {
            kind = Kind::Open(c);
            i += 1;
        } else if ")]}".contains(c) {
            kind = Kind::Close(c);
            i += 1;
        } else if c == ',' {
            kind = Kind::Comma;
            i += 1;
        } else if c == ':' {
            kind = Kind::Colon;
            i += 1;
        } else {
            let ident = c.is_alphabetic() || c == '_';
            let mut k = i + 1;
            while k < chars.len() {
                let d = chars[k].1;
                let part = if ident {
                    d.is_alphanumeric() || d == '_' || d == '#'
                } else {
                    !(d.is_whitespace() || "()[]{},:\"/".contains(d))
                };
                if !part {
                    break;
                }
                k += 1;
            }
            kind = if ident { Kind::Ident } else { Kind::Atom };
            i = k;
        }
        let (l0, c0) = (line, col);
        advance(start, i - 1, &mut line, &mut col);
        let (l1, c1) = (line, col);
        advance(i - 1, i, &mut line, &mut col);
        out.push(Token {
            kind,
            start: byte(start),
            end: byte(i),
            line: l0,
            col: c0,
            end_line: l1,
            end_col: c1,
        });
    }
    out
}

/// For each opening token, the index of its closing token (any kind of bracket closes any:
/// the text may be broken), `None` for one left open or a token that opens nothing.
fn matching(toks: &[Token]) -> Vec<Option<usize>> {
    let mut out = vec![None; toks.len()];
    let mut open = Vec::new();
    for (k, t) in toks.iter().enumerate() {
        match t.kind {
            Kind::Open(_) => open.push(k),
            Kind::Close(_) => {
                if let Some(o) = open.pop() {
                    out[o] = Some(k);
                }
            }
            _ => {}
        }
    }
    out
}

/// Deepest nesting the map follows; a group nested deeper is skipped whole (RON's own parser
/// refuses such text long before).
const MAX_DEPTH: usize = 256;

/// If a string or character literal starts at `chars[i]`, the index just past its end.
fn string_end(chars: &[(usize, char)], i: usize) -> Option<usize> {
    let at = |k: usize| chars.get(k).map(|c| c.1);
    // raw strings: r"..." and r#"..."#, also after b
    let mut k = i;
    if at(k) == Some('b') && matches!(at(k + 1), Some('"' | '\'' | 'r')) {
        k += 1;
    }
    if at(k) == Some('r') && matches!(at(k + 1), Some('"' | '#')) {
        let mut hashes = 0;
        let mut j = k + 1;
        while at(j) == Some('#') {
            hashes += 1;
            j += 1;
        }
        if at(j) != Some('"') {
            return None; // a raw identifier (r#name)
        }
        j += 1;
        while j < chars.len() {
            if chars[j].1 == '"' && (1..=hashes).all(|h| at(j + h) == Some('#')) {
                return Some(j + 1 + hashes);
            }
            j += 1;
        }
        return Some(chars.len());
    }
    let quote = at(k)?;
    if quote != '"' && quote != '\'' {
        return None;
    }
    let mut j = k + 1;
    while j < chars.len() {
        match chars[j].1 {
            '\\' => j += 2,
            c if c == quote => return Some(j + 1),
            _ => j += 1,
        }
    }
    Some(chars.len())
}

/// Where a value is written: from its first token (for a record's field, its name) to its
/// last.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Entry {
    path: String,
    start: (usize, usize),
    end: (usize, usize),
}

/// The places of the values of a RON text, by field path (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct SourceMap {
    entries: Vec<Entry>,
    by_path: HashMap<String, usize>,
}

struct Walker<'a> {
    text: &'a str,
    toks: &'a [Token],
    close: Vec<Option<usize>>,
    at: usize,
    depth: usize,
    entries: Vec<Entry>,
}

fn join(path: &str, field: &str) -> String {
    if path.is_empty() {
        field.to_string()
    } else {
        format!("{path}.{field}")
    }
}

impl Walker<'_> {
    fn peek(&self, k: usize) -> Option<Kind> {
        self.toks.get(self.at + k).map(|t| t.kind)
    }
    fn pos(&self, k: usize) -> (usize, usize) {
        let t = &self.toks[k.min(self.toks.len() - 1)];
        (t.line, t.col)
    }
    fn end_of_last(&self) -> (usize, usize) {
        let t = &self.toks[self.at.saturating_sub(1).min(self.toks.len() - 1)];
        (t.end_line, t.end_col)
    }
    fn record(&mut self, path: String, first: usize) {
        let (start, end) = (self.pos(first), self.end_of_last());
        self.entries.push(Entry { path, start, end });
    }

    /// One value at `path`; its entry starts at token `first` (its field name, if any).
    fn value(&mut self, path: &str, first: usize) {
        match self.peek(0) {
            // a missing value: only its field's name is written
            None | Some(Kind::Close(_) | Kind::Comma) => {
                if first < self.at {
                    self.record(path.to_string(), first);
                }
                return;
            }
            Some(Kind::Ident) if self.peek(1) == Some(Kind::Open('(')) => {
                self.at += 1;
                self.group(path);
            }
            Some(Kind::Open(_)) => self.group(path),
            _ => self.at += 1,
        }
        self.record(path.to_string(), first);
    }

    /// The number of values of the group opening at `self.at` (top-level commas, a trailing
    /// comma not counted), stepping over inner groups.
    fn count(&self) -> usize {
        let end = self.close[self.at].unwrap_or(self.toks.len());
        let (mut k, mut n, mut any) = (self.at + 1, 0, false);
        while k < end {
            match self.toks[k].kind {
                Kind::Open(_) => {
                    any = true;
                    k = self.close[k].unwrap_or(end);
                }
                Kind::Comma => {
                    if any {
                        n += 1;
                    }
                    any = false;
                }
                _ => any = true,
            }
            k += 1;
        }
        n + usize::from(any)
    }

    /// A group `(...)`, `[...]` or `{...}` opening at `self.at`.
    fn group(&mut self, path: &str) {
        let Some(Kind::Open(open)) = self.peek(0) else {
            return;
        };
        if self.depth >= MAX_DEPTH {
            // too deep to follow: skip it whole
            self.at = self.close[self.at].map_or(self.toks.len(), |c| c + 1);
            return;
        }
        self.depth += 1;
        self.group_body(path, open);
        self.depth -= 1;
    }

    fn group_body(&mut self, path: &str, open: char) {
        let record_like =
            open == '(' && self.peek(1) == Some(Kind::Ident) && self.peek(2) == Some(Kind::Colon);
        let n = self.count();
        self.at += 1;
        let mut i = 0;
        loop {
            match self.peek(0) {
                None => return,
                Some(Kind::Close(_)) => {
                    self.at += 1;
                    return;
                }
                Some(Kind::Comma) => {
                    self.at += 1;
                    continue;
                }
                _ => {}
            }
            let first = self.at;
            let before = self.at;
            if record_like || open == '{' {
                // a field `name: value` or a map entry `key: value`
                let key_tok = &self.toks[self.at];
                let key = self.text[key_tok.start..key_tok.end]
                    .trim_matches('"')
                    .to_string();
                if self.peek(1) == Some(Kind::Colon) {
                    self.at += 2;
                    self.value(&join(path, &key), first);
                } else {
                    self.value(&format!("{path}[{i}]"), first);
                }
            } else if open == '(' && n == 1 {
                self.value(path, first);
            } else {
                self.value(&format!("{path}[{i}]"), first);
            }
            if self.at == before {
                self.at += 1; // a stray token: skip it
            }
            i += 1;
        }
    }
}

impl SourceMap {
    /// The map of `text`.
    pub fn new(text: &str) -> SourceMap {
        let toks = tokens(text);
        let mut w = Walker {
            text,
            toks: &toks,
            close: matching(&toks),
            at: 0,
            depth: 0,
            entries: Vec::new(),
        };
        if !toks.is_empty() {
            while w.at < toks.len() {
                let before = w.at;
                w.value("", before);
                if w.at == before {
                    w.at += 1;
                }
            }
        }
        let mut by_path = HashMap::new();
        for (k, e) in w.entries.iter().enumerate() {
            // the first value written at a path is the one a check names
            by_path.entry(e.path.clone()).or_insert(k);
        }
        SourceMap {
            entries: w.entries,
            by_path,
        }
    }

    /// The line of field `path` (`elements[3].to.body`, `trucks.1.station`): of the value at
    /// the path, or at its longest leading part that is written (a field left out to take its
    /// default is reported at the record that lacks it). `None` if not even the first part of
    /// the path is in the text.
    pub fn line_of(&self, path: &str) -> Option<usize> {
        let canon = canonical(path);
        let mut cut = canon.len();
        loop {
            let prefix = &canon[..cut];
            if !prefix.is_empty() {
                if let Some(&k) = self.by_path.get(prefix) {
                    return Some(self.entries[k].start.0);
                }
            }
            cut = canon[..cut].rfind(['.', '['])?;
        }
    }

    /// The path of the innermost value written across line `line`, column `col` (from 1), or
    /// `None` outside every field (at the file's top level).
    pub fn field_at(&self, line: usize, col: usize) -> Option<String> {
        let p = (line, col);
        self.entries
            .iter()
            .filter(|e| !e.path.is_empty() && e.start <= p && p <= e.end)
            .max_by_key(|e| (e.start, std::cmp::Reverse(e.end)))
            .map(|e| e.path.clone())
    }
}

/// `path` with numeric parts written as indices (`trucks.1.station` as `trucks[1].station`).
fn canonical(path: &str) -> String {
    let mut out = String::new();
    for (k, part) in path.split('.').enumerate() {
        if k > 0 && !part.is_empty() && part.chars().all(|c| c.is_ascii_digit()) {
            out.push_str(&format!("[{part}]"));
        } else {
            if k > 0 {
                out.push('.');
            }
            out.push_str(part);
        }
    }
    out
}

/// `text` with the inner parentheses of every `Name((...))` (a name, a group of parentheses
/// holding nothing but one group of parentheses) replaced by spaces, so that lines and columns
/// stay where they were. Under RON's `UNWRAP_VARIANT_NEWTYPES` a newtype variant is written
/// `Name(...)`, its value's own parentheses left out; this lets a file keep them, as plain RON
/// writes them (`creep_law: Polach((k_a: 1.0, k_s: 1.0, spin: false))`,
/// `flange: Some((0.008, 1.2, 0.012, 0.035))`).
pub fn unwrap_double_parens(text: &str) -> String {
    let toks = tokens(text);
    let close = matching(&toks);
    let close_of = |open: usize| close[open];
    let mut blank = Vec::new();
    for k in 0..toks.len().saturating_sub(2) {
        if toks[k].kind == Kind::Ident
            && toks[k + 1].kind == Kind::Open('(')
            && toks[k + 2].kind == Kind::Open('(')
        {
            let Some(inner) = close_of(k + 2) else {
                continue;
            };
            let mut after = inner + 1;
            if toks.get(after).map(|t| t.kind) == Some(Kind::Comma) {
                after += 1;
            }
            if toks.get(after).map(|t| t.kind) == Some(Kind::Close(')'))
                && close_of(k + 1) == Some(after)
            {
                blank.push(toks[k + 2].start);
                blank.push(toks[inner].start);
            }
        }
    }
    let mut out = text.to_string();
    for b in blank {
        out.replace_range(b..b + 1, " ");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"// a comment with a "quote" and a (paren
Topology(
    name: "a (b) [c], d: e",
    bodies: [
        (name: "carbody", mass: 1.0,
         inertia: (1.0, 2.0, 3.0)),
        /* a block /* nested */ comment */
        (
            name: "{name}",
            weight: 2.0,
        ),
    ],
    wheelset_types: {
        "conical": (weight: 1.0, contact: (geometry: Conical(r0: 0.46, a: 0.75,
            flange: Some((0.008, 1.2, 0.0, 0.0))))),
    },
    elements: [
        SpringDamper(name: "s", from: (body: "carbody"),
            to: (body: "nowhere")),
    ],
    place: [(assembly: "bogie", name: "t", replace: [
        Element(SpringDamper(name: "x", k: (1.0, 2.0, 3.0))),
    ])],
)
"#;

    #[test]
    fn fields_are_found_at_their_lines() {
        let m = SourceMap::new(TEXT);
        assert_eq!(m.line_of("name"), Some(3));
        assert_eq!(m.line_of("bodies"), Some(4));
        assert_eq!(m.line_of("bodies[0]"), Some(5));
        assert_eq!(m.line_of("bodies[0].inertia[2]"), Some(6));
        assert_eq!(m.line_of("bodies[1]"), Some(8));
        assert_eq!(m.line_of("bodies[1].weight"), Some(10));
        // a field left out: the record that lacks it
        assert_eq!(m.line_of("bodies[1].inertia[0]"), Some(8));
        assert_eq!(m.line_of("wheelset_types.conical"), Some(14));
        assert_eq!(
            m.line_of("wheelset_types.conical.contact.geometry.flange.1"),
            Some(15)
        );
        assert_eq!(m.line_of("elements[0]"), Some(18));
        assert_eq!(m.line_of("elements[0].to.body"), Some(19));
        assert_eq!(m.line_of("place[0].replace[0].k[1]"), Some(22));
        assert_eq!(m.line_of("trucks.1.station"), None);
        assert_eq!(m.line_of(""), None);
    }

    #[test]
    fn positions_give_the_innermost_field() {
        let m = SourceMap::new(TEXT);
        // on `nowhere`
        assert_eq!(m.field_at(19, 26).as_deref(), Some("elements[0].to.body"));
        // on the closing parenthesis of the second body
        assert_eq!(m.field_at(11, 9).as_deref(), Some("bodies[1]"));
        // on `SpringDamper`
        assert_eq!(m.field_at(18, 9).as_deref(), Some("elements[0]"));
        // in the comment between the bodies: the list
        assert_eq!(m.field_at(7, 12).as_deref(), Some("bodies"));
        // before the record
        assert_eq!(m.field_at(1, 3), None);
    }

    #[test]
    fn broken_text_gives_a_partial_map() {
        let m = SourceMap::new("Topology(\n  bodies: [(name: \"a\",\n  mass: ");
        assert_eq!(m.line_of("bodies[0].name"), Some(2));
        assert_eq!(m.line_of("bodies[0].mass"), Some(3));
        for text in ["", ")", "(((", "[,,]", "{:}", "\"open", "r#\"x", "/* open"] {
            let _ = SourceMap::new(text);
            let _ = unwrap_double_parens(text);
        }
    }

    #[test]
    fn deep_and_long_text_is_mapped() {
        // far deeper than RON reads, and a million nested newtypes
        let deep = format!("{}{}", "(".repeat(100_000), ")".repeat(100_000));
        let _ = SourceMap::new(&deep).field_at(1, 50_000);
        let newtypes = "a(".repeat(500_000) + &")".repeat(500_000);
        assert_eq!(unwrap_double_parens(&newtypes).len(), newtypes.len());
        let _ = SourceMap::new(&newtypes);
        let doubled = "a((".repeat(100_000);
        let _ = unwrap_double_parens(&doubled);
    }

    #[test]
    fn double_parentheses_of_newtypes_are_blanked_in_place() {
        let t = "a: Polach((k_a: 1.0)), b: Some((1.0, 2.0),), c: (( 1 )), d: V((1), 2)";
        let u = unwrap_double_parens(t);
        assert_eq!(
            u,
            "a: Polach( k_a: 1.0 ), b: Some( 1.0, 2.0 ,), c: (( 1 )), d: V((1), 2)"
        );
        assert_eq!(u.len(), t.len());
        // strings and comments are left alone
        let s = "x: \"Some((1))\", // Some((2))\n";
        assert_eq!(unwrap_double_parens(s), s);
    }
}
