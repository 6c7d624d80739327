//! A small XML element tree read with `quick-xml` (W3C XML 1.0, elements and attributes only),
//! every element and attribute keeping its byte offset so that errors name `file:line:column`.
//!
//! Text between elements must be blank (scene formats such as Mitsuba's keep everything in
//! attributes); comments, the XML declaration, processing instructions and DOCTYPEs are skipped.

use crate::error::{Result, SceneError};
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::path::{Path, PathBuf};

/// Elements nested deeper than this are refused (no scene needs it; it bounds the recursion of
/// the walkers).
const MAX_DEPTH: usize = 64;

/// An attribute: name, value (entities expanded) and the byte offset of its name.
#[derive(Debug, Clone)]
pub struct Attr {
    /// Attribute name.
    pub name: String,
    /// Value, entities expanded.
    pub value: String,
    /// Byte offset of the name in the file.
    pub offset: usize,
}

/// An element with its attributes and child elements.
#[derive(Debug, Clone)]
pub struct Element {
    /// Tag name.
    pub name: String,
    /// Attributes in the order written.
    pub attrs: Vec<Attr>,
    /// Child elements in the order written.
    pub children: Vec<Element>,
    /// Byte offset of the `<` that opens the element.
    pub offset: usize,
}

impl Element {
    /// The attribute `name`, if present.
    pub fn attr(&self, name: &str) -> Option<&Attr> {
        self.attrs.iter().find(|a| a.name == name)
    }
}

/// Turns byte offsets of one file into 1-based line and column (columns count characters).
#[derive(Debug, Clone)]
pub struct Lines {
    file: PathBuf,
    starts: Vec<usize>,
    text: String,
}

impl Lines {
    /// The line table of `text`, read from `file`.
    pub fn new(file: &Path, text: &str) -> Lines {
        let mut starts = vec![0];
        starts.extend(text.bytes().enumerate().filter(|&(_, b)| b == b'\n').map(|(i, _)| i + 1));
        Lines { file: file.to_path_buf(), starts, text: text.to_string() }
    }

    /// 1-based (line, column) of byte `offset`.
    pub fn position(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.starts.partition_point(|&s| s <= offset) - 1;
        let start = self.starts[line];
        let column = self.text.get(start..offset).map_or(offset - start, |s| s.chars().count()) + 1;
        (line + 1, column)
    }

    /// An error at byte `offset`: `file:line:column: message`.
    pub fn error(&self, offset: usize, message: impl Into<String>) -> SceneError {
        SceneError { file: Some(self.file.clone()), position: Some(self.position(offset)), path: String::new(), message: message.into() }
    }
}

/// Reads the root element of `text`.
pub fn parse(text: &str, lines: &Lines) -> Result<Element> {
    let mut reader = Reader::from_str(text);
    reader.config_mut().check_end_names = true;
    // Open elements, innermost last.
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let offset = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| lines.error(reader.error_position() as usize, format!("malformed XML: {e}")))?;
        match event {
            Event::Start(_) | Event::Empty(_) if root.is_some() => {
                return Err(lines.error(offset, "malformed XML: a second root element (a file holds one `<scene>`)"));
            }
            Event::Start(e) => {
                if stack.len() >= MAX_DEPTH {
                    return Err(lines.error(offset, format!("elements nested more than {MAX_DEPTH} deep")));
                }
                stack.push(element(&e, offset, text, lines)?);
            }
            Event::Empty(e) => {
                let el = element(&e, offset, text, lines)?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None => root = Some(el),
                }
            }
            Event::End(_) => {
                let el = stack.pop().ok_or_else(|| lines.error(offset, "malformed XML: a closing tag without its opening tag"))?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None => root = Some(el),
                }
            }
            Event::Text(t) => {
                if !t.iter().all(u8::is_ascii_whitespace) {
                    return Err(lines.error(offset, "unexpected text: values go in attributes (e.g. `<float name=\"radius\" value=\"1\"/>`)"));
                }
            }
            Event::CData(_) | Event::GeneralRef(_) => return Err(lines.error(offset, "unexpected text: values go in attributes")),
            Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => {}
            Event::Eof => break,
        }
    }
    if let Some(open) = stack.last() {
        return Err(lines.error(open.offset, format!("malformed XML: `<{}>` is never closed (the file ends first)", open.name)));
    }
    root.ok_or_else(|| lines.error(0, "malformed XML: the file has no root element"))
}

fn element(e: &BytesStart<'_>, offset: usize, text: &str, lines: &Lines) -> Result<Element> {
    let name = std::str::from_utf8(e.name().as_ref()).map_err(|_| lines.error(offset, "element name is not UTF-8"))?.to_string();
    let mut attrs = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| lines.error(offset, format!("malformed XML attribute in `<{name}>`: {err}")))?;
        let key = a.key.as_ref();
        // The reader borrows `text`, so the key's address gives its offset in the file.
        let at = (key.as_ptr() as usize).checked_sub(text.as_ptr() as usize).filter(|&o| o < text.len()).unwrap_or(offset);
        let attr_name = String::from_utf8_lossy(key).into_owned();
        let value = a.unescape_value().map_err(|err| lines.error(at, format!("malformed value of attribute `{attr_name}`: {err}")))?.into_owned();
        if attrs.iter().any(|x: &Attr| x.name == attr_name) {
            return Err(lines.error(at, format!("attribute `{attr_name}` given twice")));
        }
        attrs.push(Attr { name: attr_name, value, offset: at });
    }
    Ok(Element { name, attrs, children: Vec::new(), offset })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_are_one_based_lines_and_character_columns() {
        let l = Lines::new(Path::new("f.xml"), "ab\ncdé\nx");
        assert_eq!(l.position(0), (1, 1));
        assert_eq!(l.position(3), (2, 1));
        assert_eq!(l.position(7), (2, 4), "é is one character of two bytes");
        assert_eq!(l.position(8), (3, 1));
    }

    #[test]
    fn attributes_keep_their_offsets() {
        let text = "<scene>\n  <float name=\"a\" value=\"1\"/>\n</scene>";
        let l = Lines::new(Path::new("f.xml"), text);
        let root = parse(text, &l).unwrap();
        let f = &root.children[0];
        assert_eq!(l.position(f.offset), (2, 3));
        assert_eq!(l.position(f.attr("value").unwrap().offset), (2, 19));
    }
}
