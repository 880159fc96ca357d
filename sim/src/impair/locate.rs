//! Where a `[link]` key is written, for error messages: like
//! [`teleop_shared::config::line_of_key`], and also through arrays of tables
//! (`profile[2].loss.p13_percent` is the `loss` table, or key, after the third
//! `[[….profile]]` header); a key the file does not write is located at the nearest
//! enclosing key or table it does write.

use std::collections::HashMap;

use teleop_shared::config::Source;
use teleop_shared::error::ConfigError;

/// The error "`key`: `message`" in `src`, at the line of `key` (see the module docs).
pub fn invalid(src: &Source, key: &str, message: impl Into<String>) -> ConfigError {
    ConfigError::Invalid {
        file: src.file.clone(),
        line: line_of(&src.text, key),
        key: key.to_string(),
        message: message.into(),
    }
}

/// The 1-based line of `key`, or of its nearest enclosing key or table written in `text`.
pub fn line_of(text: &str, key: &str) -> Option<usize> {
    let mut k = key;
    loop {
        if let Some(line) = exact_line(text, k) {
            return Some(line);
        }
        k = parent(k)?;
    }
}

/// `a.b[2]` → `a.b`, `a.b` → `a`, `a` → none.
fn parent(key: &str) -> Option<&str> {
    if key.ends_with(']') {
        return key.rfind('[').map(|i| &key[..i]);
    }
    key.rfind('.').map(|i| &key[..i])
}

/// The line that declares `key` as a table or assigns it, with arrays of tables indexed.
fn exact_line(text: &str, key: &str) -> Option<usize> {
    let mut arrays: HashMap<String, usize> = HashMap::new();
    let mut table = String::new();
    for (i, line) in text.lines().enumerate() {
        if let Some((header, is_array)) = header(line) {
            if is_array {
                *arrays.entry(header.clone()).or_default() += 1;
            }
            table = indexed(&header, &arrays);
            if table == key {
                return Some(i + 1);
            }
        } else if let Some(k) = assigned(line) {
            let full = if table.is_empty() {
                k
            } else {
                format!("{table}.{k}")
            };
            if full == key {
                return Some(i + 1);
            }
        }
    }
    None
}

/// `a.b.c` with the index of the latest element after each prefix that is an array of
/// tables seen so far (`a.b[1].c`).
fn indexed(header: &str, arrays: &HashMap<String, usize>) -> String {
    let (mut plain, mut out) = (String::new(), String::new());
    for part in header.split('.') {
        for s in [&mut plain, &mut out] {
            if !s.is_empty() {
                s.push('.');
            }
            s.push_str(part);
        }
        if let Some(n) = arrays.get(&plain) {
            out.push_str(&format!("[{}]", n - 1));
        }
    }
    out
}

/// The table a line declares and whether it is an array element (`[[a.b]]`).
fn header(line: &str) -> Option<(String, bool)> {
    let t = line.trim();
    let (inner, is_array) = if let Some(r) = t.strip_prefix("[[") {
        (r.split("]]").next()?, true)
    } else {
        (t.strip_prefix('[')?.split(']').next()?, false)
    };
    Some((inner.replace(['"', ' '], ""), is_array))
}

/// The key a line assigns (`k = v`, `a.k = v`).
fn assigned(line: &str) -> Option<String> {
    let t = line.trim();
    if t.starts_with('#') || t.starts_with('[') {
        return None;
    }
    let (k, _) = t.split_once('=')?;
    let k = k.replace(['"', ' '], "");
    (!k.is_empty()).then_some(k)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "[link.m]\ndelay_ms = 1\n\
                        [[link.m.profile]]\nat_s = 0\n\
                        [[link.m.profile]]\nat_s = 1\nloss = { model = \"none\" }\n\
                        [link.m.profile.jitter]\nms = 3\n\
                        [link.m.status]\ndelay_ms = 2\n";

    #[test]
    fn keys_inside_arrays_of_tables_are_found_by_index() {
        assert_eq!(line_of(TEXT, "link.m.delay_ms"), Some(2));
        assert_eq!(line_of(TEXT, "link.m.profile[0].at_s"), Some(4));
        assert_eq!(line_of(TEXT, "link.m.profile[1].at_s"), Some(6));
        assert_eq!(line_of(TEXT, "link.m.profile[1].jitter.ms"), Some(9));
        assert_eq!(line_of(TEXT, "link.m.status.delay_ms"), Some(11));
    }

    #[test]
    fn an_unwritten_key_is_located_at_what_encloses_it() {
        // Inside an inline table: the line of `loss`.
        assert_eq!(line_of(TEXT, "link.m.profile[1].loss.p13_percent"), Some(7));
        // A default value: the segment's header.
        assert_eq!(line_of(TEXT, "link.m.profile[0].ramp_s"), Some(3));
        assert_eq!(line_of(TEXT, "elsewhere.x"), None);
    }
}
