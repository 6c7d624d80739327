//! Map a JSON path from a deserialization error back to a `line:column` in the
//! scene file's source text.
//!
//! Scenes are deserialized through `serde_json::Value`, which throws away all
//! source positions, so serde (via `serde_path_to_error`) can only tell us
//! *where in the document tree* something went wrong, e.g. `objects[3].radius`.
//! To print `scene.json:14:23` instead, this module re-reads the original text
//! with a small hand-written scanner and follows the path to the value (or key)
//! it names.
//!
//! The scanner makes a single pass over the text: values off the path are
//! skipped without recursion (so deeply nested input cannot overflow the
//! stack), and values on the path are descended into as they are met, which
//! also lets duplicate keys resolve like `serde_json` does (the last one
//! wins). It never panics; malformed or truncated text simply yields `None`
//! once the path can no longer be followed, or the position already found.

/// One step of a JSON path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PathSegment {
    /// A member of an object, by key.
    Key(String),
    /// An element of an array, by 0-based index.
    Index(usize),
}

/// Parses a path written as `serde_path_to_error` prints it: `objects[3].radius`,
/// `materials.red.kd`, `lights[0]`, `.` or empty for the root.
///
/// Keys are everything between separators (`.` and a well-formed `[N]`), so
/// plain identifiers, digits, dashes and underscores all work; a `[` that does
/// not open a well-formed index is kept as part of the key. A key may also be
/// written double-quoted (`"a.b"[0]`) with backslash escapes (`\"`, `\\`, `\n`,
/// `\t`, `\r`, `\0`, `\u{..}`) when it contains separators itself.
pub fn parse_path(path: &str) -> Vec<PathSegment> {
    let chars: Vec<char> = path.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        match chars[i] {
            '.' => i += 1,
            '[' => {
                if let Some((index, next)) = bracket_index(&chars, i) {
                    out.push(PathSegment::Index(index));
                    i = next;
                } else {
                    let (key, next) = plain_key(&chars, i);
                    out.push(PathSegment::Key(key));
                    i = next;
                }
            }
            '"' => {
                let (key, next) = quoted_key(&chars, i).unwrap_or_else(|| plain_key(&chars, i));
                out.push(PathSegment::Key(key));
                i = next;
            }
            _ => {
                let (key, next) = plain_key(&chars, i);
                out.push(PathSegment::Key(key));
                i = next;
            }
        }
    }
    out
}

/// `[digits]` starting at `chars[i] == '['`: the index and the position after `]`.
fn bracket_index(chars: &[char], i: usize) -> Option<(usize, usize)> {
    let mut j = i + 1;
    let mut value: usize = 0;
    while let Some(&c) = chars.get(j) {
        if let Some(d) = c.to_digit(10) {
            value = value.checked_mul(10)?.checked_add(d as usize)?;
            j += 1;
        } else {
            break;
        }
    }
    if j == i + 1 || chars.get(j) != Some(&']') {
        return None;
    }
    Some((value, j + 1))
}

/// An unquoted key starting at `i` (whose first char is taken as-is), up to the
/// next `.` or well-formed `[N]`.
fn plain_key(chars: &[char], i: usize) -> (String, usize) {
    let mut key = String::new();
    let mut j = i;
    while let Some(&c) = chars.get(j) {
        if j > i && (c == '.' || (c == '[' && bracket_index(chars, j).is_some())) {
            break;
        }
        key.push(c);
        j += 1;
    }
    (key, j)
}

/// A double-quoted key starting at `chars[i] == '"'`; `None` if unterminated.
fn quoted_key(chars: &[char], i: usize) -> Option<(String, usize)> {
    let mut key = String::new();
    let mut j = i + 1;
    loop {
        let c = *chars.get(j)?;
        j += 1;
        match c {
            '"' => return Some((key, j)),
            '\\' => {
                let e = *chars.get(j)?;
                j += 1;
                match e {
                    'n' => key.push('\n'),
                    't' => key.push('\t'),
                    'r' => key.push('\r'),
                    '0' => key.push('\0'),
                    'u' if chars.get(j) == Some(&'{') => {
                        let close = (j..chars.len()).find(|&k| chars[k] == '}')?;
                        let hex: String = chars[j + 1..close].iter().collect();
                        let ch = u32::from_str_radix(&hex, 16)
                            .ok()
                            .and_then(char::from_u32)
                            .unwrap_or('\u{FFFD}');
                        key.push(ch);
                        j = close + 1;
                    }
                    other => key.push(other),
                }
            }
            other => key.push(other),
        }
    }
}

/// 1-based (line, column) of the start of the value at `path` in `source`
/// (column counted in characters, not bytes).
///
/// For a path that names an object member which is absent (or an array
/// element past the end), returns the position of the innermost enclosing
/// value that exists, so "missing key" errors point at the object. Returns
/// `None` only if the source isn't parseable far enough to reach the path.
pub fn locate(source: &str, path: &[PathSegment]) -> Option<(usize, usize)> {
    find(source, path).map(|hit| hit.value)
}

/// Like [`locate`] but for a key: the position of the opening quote of the
/// member's key string itself (useful for "unknown field" errors).
///
/// Falls back to [`locate`] behaviour when the path's last segment is an
/// index, the path is empty, or the member is absent.
pub fn locate_key(source: &str, path: &[PathSegment]) -> Option<(usize, usize)> {
    find(source, path).map(|hit| hit.key.unwrap_or(hit.value))
}

/// A (line, column) position, both 1-based.
type Pos = (usize, usize);

/// What following a path produced.
#[derive(Clone, Copy, Debug)]
struct Hit {
    /// Start of the value reached (the target, or the deepest existing one).
    value: Pos,
    /// Opening quote of the target member's key, when the path ends in a key.
    key: Option<Pos>,
    /// Whether the whole path was followed.
    exact: bool,
}

fn find(source: &str, path: &[PathSegment]) -> Option<Hit> {
    let mut s = Scanner::new(source);
    if source.starts_with('\u{FEFF}') {
        // A byte-order mark is invisible in editors: skip it without a column.
        s.pos = '\u{FEFF}'.len_utf8();
    }
    let hit = s.walk(path)?;
    if s.failed && !hit.exact {
        None
    } else {
        Some(hit)
    }
}

/// Byte cursor over the source that tracks line and (character) column.
struct Scanner<'a> {
    src: &'a [u8],
    pos: usize,
    line: usize,
    col: usize,
    failed: bool,
}

impl<'a> Scanner<'a> {
    fn new(source: &'a str) -> Self {
        Scanner {
            src: source.as_bytes(),
            pos: 0,
            line: 1,
            col: 1,
            failed: false,
        }
    }

    fn here(&self) -> Pos {
        (self.line, self.col)
    }

    fn peek(&self) -> Option<u8> {
        self.src.get(self.pos).copied()
    }

    fn bump(&mut self) -> Option<u8> {
        let b = self.peek()?;
        self.pos += 1;
        if b == b'\n' {
            self.line += 1;
            self.col = 1;
        } else if b & 0xC0 != 0x80 {
            // Count a character at its first byte, not at UTF-8 continuations.
            self.col += 1;
        }
        Some(b)
    }

    fn fail(&mut self) {
        self.failed = true;
    }

    fn skip_ws(&mut self) {
        while let Some(b' ' | b'\t' | b'\n' | b'\r') = self.peek() {
            self.bump();
        }
    }

    /// Follows `path` into the value at the cursor, consuming that value.
    fn walk(&mut self, path: &[PathSegment]) -> Option<Hit> {
        self.skip_ws();
        let start = self.here();
        let Some(first) = self.peek() else {
            self.fail();
            return None;
        };
        let here = Hit {
            value: start,
            key: None,
            exact: path.is_empty(),
        };
        match path.first() {
            None => {
                // A value starts here; report it even if it turns out to be
                // malformed or truncated further on.
                if matches!(
                    first,
                    b'{' | b'[' | b'"' | b'-' | b'0'..=b'9' | b't' | b'f' | b'n'
                ) {
                    self.skip_value();
                    Some(here)
                } else {
                    self.fail();
                    None
                }
            }
            Some(PathSegment::Key(key)) if first == b'{' => self.walk_object(key, &path[1..], here),
            Some(PathSegment::Index(index)) if first == b'[' => {
                self.walk_array(*index, &path[1..], here)
            }
            Some(_) => {
                // Type mismatch: the deepest existing value is this one.
                if self.skip_value() { Some(here) } else { None }
            }
        }
    }

    /// Walks an object (cursor on `{`) looking for the member `key`; the last
    /// matching member wins. `fallback` is the object itself.
    fn walk_object(&mut self, key: &str, rest: &[PathSegment], fallback: Hit) -> Option<Hit> {
        self.bump();
        let mut best: Option<Hit> = None;
        let give_up = |best: Option<Hit>| best.filter(|h| h.exact);
        self.skip_ws();
        if self.peek() == Some(b'}') {
            self.bump();
            return Some(fallback);
        }
        loop {
            self.skip_ws();
            if self.peek() != Some(b'"') {
                self.fail();
                return give_up(best);
            }
            let key_pos = self.here();
            let mut name = Vec::new();
            if !self.scan_string(Some(&mut name)) {
                return give_up(best);
            }
            self.skip_ws();
            if self.peek() != Some(b':') {
                self.fail();
                return give_up(best);
            }
            self.bump();
            if name == key.as_bytes() {
                if let Some(mut hit) = self.walk(rest) {
                    if rest.is_empty() {
                        hit.key = Some(key_pos);
                    }
                    best = Some(hit);
                }
                if self.failed {
                    return give_up(best);
                }
            } else if !self.skip_value() {
                return give_up(best);
            }
            self.skip_ws();
            match self.bump() {
                Some(b',') => continue,
                Some(b'}') => break,
                _ => {
                    self.fail();
                    return give_up(best);
                }
            }
        }
        Some(best.unwrap_or(fallback))
    }

    /// Walks an array (cursor on `[`) looking for element `index`.
    /// `fallback` is the array itself.
    fn walk_array(&mut self, index: usize, rest: &[PathSegment], fallback: Hit) -> Option<Hit> {
        self.bump();
        let mut best: Option<Hit> = None;
        let give_up = |best: Option<Hit>| best.filter(|h| h.exact);
        self.skip_ws();
        if self.peek() == Some(b']') {
            self.bump();
            return Some(fallback);
        }
        let mut n = 0usize;
        loop {
            if n == index {
                best = self.walk(rest);
                if self.failed {
                    return give_up(best);
                }
            } else if !self.skip_value() {
                return give_up(best);
            }
            n = n.saturating_add(1);
            self.skip_ws();
            match self.bump() {
                Some(b',') => continue,
                Some(b']') => break,
                _ => {
                    self.fail();
                    return give_up(best);
                }
            }
        }
        Some(best.unwrap_or(fallback))
    }

    /// Skips one value without recursion. Lenient about the order of `,` and
    /// `:` inside containers (it only needs to find the value's end), strict
    /// about tokens and bracket matching. Returns false (and fails) on error.
    fn skip_value(&mut self) -> bool {
        let mut stack: Vec<u8> = Vec::new();
        loop {
            self.skip_ws();
            let Some(b) = self.peek() else {
                self.fail();
                return false;
            };
            match b {
                b'{' | b'[' => {
                    self.bump();
                    stack.push(if b == b'{' { b'}' } else { b']' });
                    continue;
                }
                b'}' | b']' => {
                    if stack.pop() != Some(b) {
                        self.fail();
                        return false;
                    }
                    self.bump();
                }
                b',' | b':' => {
                    if stack.is_empty() {
                        self.fail();
                        return false;
                    }
                    self.bump();
                    continue;
                }
                b'"' => {
                    if !self.scan_string(None) {
                        return false;
                    }
                }
                _ => {
                    if !self.scan_scalar() {
                        return false;
                    }
                }
            }
            if stack.is_empty() {
                return true;
            }
        }
    }

    /// Scans a number or `true`/`false`/`null`.
    fn scan_scalar(&mut self) -> bool {
        for word in [&b"true"[..], b"false", b"null"] {
            if self.src[self.pos..].starts_with(word) {
                for _ in 0..word.len() {
                    self.bump();
                }
                return true;
            }
        }
        let begin = self.pos;
        while let Some(b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E') = self.peek() {
            self.bump();
        }
        if self.pos == begin {
            self.fail();
            return false;
        }
        true
    }

    /// Scans a string (cursor on `"`), decoding it into `out` when given.
    /// Returns false (and fails) on an unterminated string or bad escape.
    fn scan_string(&mut self, mut out: Option<&mut Vec<u8>>) -> bool {
        self.bump();
        loop {
            let Some(b) = self.bump() else {
                self.fail();
                return false;
            };
            match b {
                b'"' => return true,
                b'\\' => {
                    let decoded = match self.bump() {
                        Some(b'"') => '"',
                        Some(b'\\') => '\\',
                        Some(b'/') => '/',
                        Some(b'b') => '\u{8}',
                        Some(b'f') => '\u{c}',
                        Some(b'n') => '\n',
                        Some(b'r') => '\r',
                        Some(b't') => '\t',
                        Some(b'u') => match self.scan_unicode_escape() {
                            Some(c) => c,
                            None => return false,
                        },
                        _ => {
                            self.fail();
                            return false;
                        }
                    };
                    if let Some(buf) = out.as_deref_mut() {
                        let mut tmp = [0u8; 4];
                        buf.extend_from_slice(decoded.encode_utf8(&mut tmp).as_bytes());
                    }
                }
                _ => {
                    if let Some(buf) = out.as_deref_mut() {
                        buf.push(b);
                    }
                }
            }
        }
    }

    /// After `\u`: reads `XXXX`, pairing a high surrogate with a following
    /// `\uXXXX` low surrogate. Unpaired surrogates decode to U+FFFD.
    fn scan_unicode_escape(&mut self) -> Option<char> {
        let first = self.scan_hex4()?;
        if (0xD800..0xDC00).contains(&first) {
            if self.src.get(self.pos) == Some(&b'\\') && self.src.get(self.pos + 1) == Some(&b'u') {
                self.bump();
                self.bump();
                let second = self.scan_hex4()?;
                if (0xDC00..0xE000).contains(&second) {
                    let c = 0x10000 + ((first - 0xD800) << 10) + (second - 0xDC00);
                    return Some(char::from_u32(c).unwrap_or('\u{FFFD}'));
                }
            }
            return Some('\u{FFFD}');
        }
        Some(char::from_u32(first).unwrap_or('\u{FFFD}'))
    }

    fn scan_hex4(&mut self) -> Option<u32> {
        let mut value = 0u32;
        for _ in 0..4 {
            let digit = self.peek().and_then(|b| (b as char).to_digit(16));
            match digit {
                Some(d) => {
                    self.bump();
                    value = value * 16 + d;
                }
                None => {
                    self.fail();
                    return None;
                }
            }
        }
        Some(value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Vec<PathSegment> {
        parse_path(s)
    }

    fn key(s: &str) -> PathSegment {
        PathSegment::Key(s.to_string())
    }

    /// Prints a path the way `serde_path_to_error` does.
    fn format_path(path: &[PathSegment]) -> String {
        if path.is_empty() {
            return ".".to_string();
        }
        let mut out = String::new();
        for (i, seg) in path.iter().enumerate() {
            match seg {
                PathSegment::Index(n) => out.push_str(&format!("[{n}]")),
                PathSegment::Key(k) => {
                    if i > 0 {
                        out.push('.');
                    }
                    out.push_str(k);
                }
            }
        }
        out
    }

    const SCENE: &str = r#"{
  "objects": [
    { "type": "sphere", "radius": 1.0 },
    {
      "type": "mesh",
      "transform": {
        "translate": [0, 1, 2],
        "rotate": { "axis": [0, 1, 0], "angle": 45 }
      }
    }
  ]
}"#;

    #[test]
    fn root() {
        assert_eq!(locate(SCENE, &p("")), Some((1, 1)));
        assert_eq!(locate(SCENE, &p(".")), Some((1, 1)));
        assert_eq!(locate("\n\n   [1]", &[]), Some((3, 4)));
        assert_eq!(locate("\u{FEFF}{}", &[]), Some((1, 1)));
        assert_eq!(locate("   ", &[]), None);
        assert_eq!(locate("", &[]), None);
    }

    #[test]
    fn top_level_key() {
        let src = "{\n  \"width\": 640,\n  \"height\": 480\n}";
        assert_eq!(locate(src, &p("width")), Some((2, 12)));
        assert_eq!(locate(src, &p("height")), Some((3, 13)));
        assert_eq!(locate(SCENE, &p("objects")), Some((2, 14)));
    }

    #[test]
    fn nested_array_element() {
        let src = r#"{"objects": [1, {"r": 2}, 3]}"#;
        assert_eq!(locate(src, &p("objects[0]")), Some((1, 14)));
        assert_eq!(locate(src, &p("objects[1]")), Some((1, 17)));
        assert_eq!(locate(src, &p("objects[1].r")), Some((1, 23)));
        assert_eq!(locate(src, &p("objects[2]")), Some((1, 27)));
        let matrix = "[[1,2],[3,4]]";
        assert_eq!(locate(matrix, &p("[1][0]")), Some((1, 9)));
        assert_eq!(locate(matrix, &p("[1][1]")), Some((1, 11)));
    }

    #[test]
    fn deep_path() {
        assert_eq!(locate(SCENE, &p("objects[0].radius")), Some((3, 35)));
        assert_eq!(locate(SCENE, &p("objects[1]")), Some((4, 5)));
        assert_eq!(
            locate(SCENE, &p("objects[1].transform.rotate")),
            Some((8, 19))
        );
        assert_eq!(
            locate(SCENE, &p("objects[1].transform.rotate.angle")),
            Some((8, 49))
        );
        assert_eq!(
            locate(SCENE, &p("objects[1].transform.rotate.axis[2]")),
            Some((8, 36))
        );
    }

    #[test]
    fn escaped_quotes_before_target() {
        let src = r#"{"a\"b": "x\"y\\", "c": 5}"#;
        assert_eq!(locate(src, &p("c")), Some((1, 25)));
        assert_eq!(locate(src, &[key("a\"b")]), Some((1, 10)));
        assert_eq!(locate_key(src, &[key("a\"b")]), Some((1, 2)));
        // A key spelled with escapes matches its decoded form.
        let src = r#"{"\u0041": 1, "\ud83d\ude00": 2, "tab\tx": 3}"#;
        assert_eq!(locate(src, &[key("A")]), Some((1, 12)));
        assert_eq!(locate(src, &[key("😀")]), Some((1, 31)));
        assert_eq!(locate(src, &[key("tab\tx")]), Some((1, 44)));
    }

    #[test]
    fn unicode_columns_count_characters() {
        let src = r#"{"name": "héllo wörld ✨", "r": 2}"#;
        assert_eq!(locate(src, &p("r")), Some((1, 32)));
        assert_eq!(locate_key(src, &p("r")), Some((1, 27)));
        let src = "{\"ключ\": [\"日本\", 7]}";
        assert_eq!(
            locate(src, &[key("ключ"), PathSegment::Index(1)]),
            Some((1, 17))
        );
    }

    #[test]
    fn crlf_line_endings() {
        let src = "{\r\n  \"a\": 1,\r\n  \"b\": [\r\n    true\r\n  ]\r\n}";
        assert_eq!(locate(src, &p("a")), Some((2, 8)));
        assert_eq!(locate(src, &p("b")), Some((3, 8)));
        assert_eq!(locate(src, &p("b[0]")), Some((4, 5)));
        assert_eq!(locate_key(src, &p("b")), Some((3, 3)));
    }

    #[test]
    fn missing_key_points_at_parent_object() {
        assert_eq!(locate(SCENE, &p("objects[0].material")), Some((3, 5)));
        assert_eq!(locate_key(SCENE, &p("objects[0].material")), Some((3, 5)));
        assert_eq!(
            locate(SCENE, &p("objects[1].transform.scale")),
            Some((6, 20))
        );
        assert_eq!(
            locate(SCENE, &p("objects[1].transform.scale.x")),
            Some((6, 20))
        );
        assert_eq!(locate(SCENE, &p("camera")), Some((1, 1)));
        assert_eq!(locate(SCENE, &p("camera.fov")), Some((1, 1)));
        assert_eq!(locate(r#"{"a": {}}"#, &p("a.b")), Some((1, 7)));
    }

    #[test]
    fn out_of_range_index_points_at_array() {
        assert_eq!(locate(SCENE, &p("objects[5]")), Some((2, 14)));
        assert_eq!(locate(SCENE, &p("objects[5].radius")), Some((2, 14)));
        assert_eq!(locate(r#"{"a": []}"#, &p("a[0]")), Some((1, 7)));
        assert_eq!(
            locate("[1, 2]", &p(&format!("[{}]", usize::MAX))),
            Some((1, 1))
        );
    }

    #[test]
    fn type_mismatch_points_at_value() {
        // `radius` is a number, so `radius.x` stops there.
        assert_eq!(locate(SCENE, &p("objects[0].radius.x")), Some((3, 35)));
        assert_eq!(locate(SCENE, &p("objects.x")), Some((2, 14)));
        assert_eq!(locate(SCENE, &p("[0]")), Some((1, 1)));
    }

    #[test]
    fn duplicate_keys_last_wins() {
        let src = r#"{"a": 1, "a": 2}"#;
        assert_eq!(locate(src, &p("a")), Some((1, 15)));
        assert_eq!(locate_key(src, &p("a")), Some((1, 10)));
        let src = r#"{"a": {"b": 1}, "a": {}}"#;
        assert_eq!(locate(src, &p("a.b")), Some((1, 22)));
    }

    #[test]
    fn truncated_input_does_not_panic() {
        let src = r#"{"a": [1, 2, {"b": "#;
        assert_eq!(locate(src, &p("a[1]")), Some((1, 11)));
        assert_eq!(locate(src, &p("a[2].b")), None);
        assert_eq!(locate(src, &p("a[5]")), None);
        assert_eq!(locate(src, &p("z")), None);
        assert_eq!(locate(r#"{"a": 1"#, &p("a")), Some((1, 7)));
        assert_eq!(locate(r#"{"a": }"#, &p("a")), None);

        let paths = [
            "",
            "objects",
            "objects[1].transform.rotate.angle",
            "objects[0].material",
            "objects[9]",
            "x.y[3]",
        ];
        let full: Vec<_> = paths.iter().map(|s| locate(SCENE, &p(s))).collect();
        for (end, _) in SCENE.char_indices() {
            let prefix = &SCENE[..end];
            for (path, full) in paths.iter().zip(&full) {
                let got = locate(prefix, &p(path));
                let _ = locate_key(prefix, &p(path));
                // Whatever a prefix finds must agree with the complete text
                // (fallbacks are only reported once their container is complete).
                if got.is_some() {
                    assert_eq!(got, *full, "{path:?} at {end}");
                }
            }
        }
    }

    #[test]
    fn malformed_input_does_not_panic() {
        let nasty = [
            "}",
            "]",
            "[[[[",
            "{{",
            "{\"",
            "\"\\u12",
            "\"\\ud83d\\u",
            "\"\\x\"",
            "{\"a\":tru",
            "{\"a\" 1}",
            "{\"a\":1,}",
            "[1,]",
            "[1 2]",
            "{]",
            "[}",
            "-",
            "\"\u{0}\"",
            ",",
            ":",
            "nul",
            "{\"a\":\"\\ud800\"}",
            "\u{FEFF}",
            "[\"é",
            "{\"é\":[{\"\\",
        ];
        for src in nasty {
            for path in ["", "a", "a[0]", "[0]", "[0][0].a"] {
                let _ = locate(src, &p(path));
                let _ = locate_key(src, &p(path));
            }
        }
        assert_eq!(locate("[}", &p("[0]")), None);
        assert_eq!(locate("{\"a\":tru", &p("a")), Some((1, 6)));
    }

    #[test]
    fn deep_nesting_is_iterative() {
        let depth = 200_000;
        let src = format!("{}{}", "[".repeat(depth), "]".repeat(depth));
        assert_eq!(locate(&src, &[]), Some((1, 1)));
        let src = format!(
            "{{\"skip\": {}{}, \"t\": 1}}",
            "[".repeat(depth),
            "]".repeat(depth)
        );
        assert_eq!(locate(&src, &p("t")), Some((1, 2 * depth + 17)));
        let src = "[".repeat(depth);
        // Truncated after the target: the target's start is still known.
        assert_eq!(locate(&src, &p("[0][0][0]")), Some((1, 4)));
    }

    #[test]
    fn parse_path_forms() {
        use PathSegment::Index;
        assert_eq!(p("a[2].b"), vec![key("a"), Index(2), key("b")]);
        assert_eq!(p("[0]"), vec![Index(0)]);
        assert_eq!(p(""), vec![]);
        assert_eq!(p("."), vec![]);
        assert_eq!(
            p("objects[3].radius"),
            vec![key("objects"), Index(3), key("radius")]
        );
        assert_eq!(
            p("materials.red.kd"),
            vec![key("materials"), key("red"), key("kd")]
        );
        assert_eq!(p("lights[0]"), vec![key("lights"), Index(0)]);
        assert_eq!(
            p("a-b_c.d1[10][2]"),
            vec![key("a-b_c"), key("d1"), Index(10), Index(2)]
        );
        assert_eq!(p("m.0"), vec![key("m"), key("0")]);
        assert_eq!(p("a[x].b"), vec![key("a[x]"), key("b")]);
        assert_eq!(p(r#""a.b[1]".c"#), vec![key("a.b[1]"), key("c")]);
        assert_eq!(p(r#"m."say \"hi\"""#), vec![key("m"), key("say \"hi\"")]);
        assert_eq!(p(r#"m."x\u{e9}""#), vec![key("m"), key("xé")]);
        assert_eq!(p("\"open"), vec![key("\"open")]);
        assert_eq!(
            p("[99999999999999999999999]"),
            vec![key("[99999999999999999999999]")]
        );
    }

    #[test]
    fn parse_path_round_trips() {
        for s in [
            "a[2].b",
            "[0]",
            "objects[3].radius",
            "materials.red.kd",
            "lights[0]",
        ] {
            assert_eq!(format_path(&p(s)), s);
        }
        // The root prints as `.`, and both spellings parse back to it.
        assert_eq!(format_path(&p("")), ".");
        assert_eq!(p(&format_path(&[])), vec![]);
        let path = vec![key("a"), PathSegment::Index(2), key("b")];
        assert_eq!(p(&format_path(&path)), path);
    }

    #[test]
    fn locate_key_points_at_opening_quote() {
        assert_eq!(
            locate_key(SCENE, &p("objects[1].transform.rotate.angle")),
            Some((8, 40))
        );
        assert_eq!(locate_key(SCENE, &p("objects[1].transform")), Some((6, 7)));
        assert_eq!(locate_key(SCENE, &p("objects")), Some((2, 3)));
        // Paths ending in an index, and the root, fall back to the value.
        assert_eq!(locate_key(SCENE, &p("objects[1]")), Some((4, 5)));
        assert_eq!(locate_key(SCENE, &[]), Some((1, 1)));
    }
}
