//! The CSV reader of every command (trajectories, pressure sequences, bench tests) and the
//! quoting of the CSV they write.
//!
//! The format is plain CSV with a header row naming the columns; units are in the names
//! (`x_m`, `payload_kg`, `p1_kpa`). Lines whose first non-blank character is `#` are comments
//! and blank lines are skipped, anywhere. Fields are trimmed; a field may be quoted
//! (`"a, b"`, `""` for a quote) but not span lines. Every row has as many fields as the
//! header. Anything else is an error naming the file and the line
//! (`trajectory.csv:7: y_m: "abc" is not a number`).
//!
//! Hand-parsed rather than with the `csv` crate: the format is this small, and the errors
//! can say exactly which line and column is wrong.

use std::path::Path;

use crate::error::{Error, ErrorKind, Result};

/// A parsed CSV file: header and rows, with their line numbers.
#[derive(Clone, Debug)]
pub struct Table {
    /// Where the text came from (a path as given), for messages.
    pub label: String,
    /// 1-based line of the header.
    pub header_line: usize,
    /// Column names, trimmed.
    pub columns: Vec<String>,
    /// Data rows.
    pub rows: Vec<Row>,
    /// The first line when it is a comment (a pressure file's `# ancf track:` line), trimmed.
    pub first_comment: Option<String>,
}

/// One data row.
#[derive(Clone, Debug)]
pub struct Row {
    /// 1-based line in the file.
    pub line: usize,
    /// Fields, trimmed, as many as the header has columns.
    pub fields: Vec<String>,
}

/// The header a trajectory or pressure file starts with, for the message of a file without.
pub(crate) const TRAJECTORY_HEADER: &str = "x_m,y_m";

fn skip_blanks(chars: &mut std::iter::Peekable<std::str::Chars<'_>>) {
    while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
        chars.next();
    }
}

/// Splits one line into trimmed fields; quotes group commas.
fn split_fields(line: &str) -> std::result::Result<Vec<String>, &'static str> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        skip_blanks(&mut chars);
        let mut field = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                    None => return Err("a quoted field is not closed on its line"),
                }
            }
            skip_blanks(&mut chars);
            match chars.next() {
                None => {
                    fields.push(field);
                    return Ok(fields);
                }
                Some(',') => fields.push(field),
                Some(_) => return Err("text after a closing quote"),
            }
        } else {
            loop {
                match chars.next() {
                    None => {
                        fields.push(field.trim().to_string());
                        return Ok(fields);
                    }
                    Some(',') => break,
                    Some('"') => return Err("a quote inside an unquoted field"),
                    Some(c) => field.push(c),
                }
            }
            fields.push(field.trim().to_string());
        }
    }
}

/// Checks a header line: every column named, none twice.
fn check_header(fields: &[String], label: &str, line: usize) -> Result<()> {
    for (k, name) in fields.iter().enumerate() {
        if name.is_empty() {
            return Err(Error::invalid(format!(
                "{label}:{line}: header column {} has no name",
                k + 1
            )));
        }
        if fields[..k].contains(name) {
            return Err(Error::invalid(format!(
                "{label}:{line}: header: column {name:?} appears twice"
            )));
        }
    }
    Ok(())
}

/// The text of a file (`-`: standard input) and the label that names it in messages.
pub fn read_text(path: &Path) -> Result<(String, String)> {
    if path.as_os_str() == "-" {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin(), &mut text)
            .map_err(|e| Error::new(ErrorKind::Io, format!("cannot read standard input: {e}")))?;
        return Ok(("<stdin>".to_string(), text));
    }
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::new(ErrorKind::Io, format!("cannot read {label}: {e}")))?;
    Ok((label, text))
}

impl Table {
    /// Parses CSV text; `label` names it in messages.
    pub fn parse(text: &str, label: &str) -> Result<Self> {
        Table::parse_expecting(text, label, TRAJECTORY_HEADER)
    }

    /// Parses CSV text whose header should look like `example` (named in the message of a
    /// file without a header).
    pub fn parse_expecting(text: &str, label: &str, example: &str) -> Result<Self> {
        let mut rows = Vec::new();
        let mut table = Table::visit(text, label, example, |_, row| {
            rows.push(row.clone());
            Ok(())
        })?;
        table.rows = rows;
        Ok(table)
    }

    /// Parses CSV text row by row: each data row goes to `on_row` with the table so far (its
    /// header; no rows), and the header-only table is returned. Memory stays that of one
    /// row, whatever the number of rows.
    pub fn visit(
        text: &str,
        label: &str,
        example: &str,
        on_row: impl FnMut(&Table, &Row) -> Result<()>,
    ) -> Result<Self> {
        Table::visit_lines(text.lines().map(Ok), label, example, on_row)
    }

    /// [`Table::visit`] on a reader, line by line: memory stays that of one line, not of the
    /// file (`ancf replay` on a million rows).
    pub fn visit_reader(
        reader: impl std::io::BufRead,
        label: &str,
        example: &str,
        on_row: impl FnMut(&Table, &Row) -> Result<()>,
    ) -> Result<Self> {
        let lines = reader
            .lines()
            .map(|l| l.map_err(|e| Error::new(ErrorKind::Io, format!("cannot read {label}: {e}"))));
        Table::visit_lines(lines, label, example, on_row)
    }

    fn visit_lines<S: AsRef<str>>(
        lines: impl Iterator<Item = Result<S>>,
        label: &str,
        example: &str,
        mut on_row: impl FnMut(&Table, &Row) -> Result<()>,
    ) -> Result<Self> {
        let mut first_comment = None;
        let mut table: Option<Table> = None;
        let mut row = Row {
            line: 0,
            fields: Vec::new(),
        };
        for (i, raw) in lines.enumerate() {
            let raw = raw?;
            let line = i + 1;
            let raw = raw.as_ref();
            let raw = if i == 0 {
                raw.strip_prefix('\u{feff}').unwrap_or(raw)
            } else {
                raw
            };
            let trimmed = raw.trim();
            if i == 0 && trimmed.starts_with('#') {
                first_comment = Some(trimmed.to_string());
            }
            if trimmed.is_empty() || trimmed.starts_with('#') {
                continue;
            }
            let fields = split_fields(trimmed)
                .map_err(|e| Error::invalid(format!("{label}:{line}: {e}")))?;
            match &table {
                None => {
                    check_header(&fields, label, line)?;
                    table = Some(Table {
                        label: label.to_string(),
                        header_line: line,
                        columns: fields,
                        rows: Vec::new(),
                        first_comment: first_comment.clone(),
                    });
                }
                Some(t) => {
                    if fields.len() != t.columns.len() {
                        return Err(Error::invalid(format!(
                            "{label}:{line}: {}, but the header has {} ({})",
                            count(fields.len(), "field"),
                            count(t.columns.len(), "column"),
                            t.columns.join(",")
                        )));
                    }
                    row.line = line;
                    row.fields = fields;
                    on_row(t, &row)?;
                }
            }
        }
        table.ok_or_else(|| {
            Error::invalid(format!(
                "{label}: no header line (expected column names such as {example})"
            ))
        })
    }

    /// Reads and parses a file; its path as given names it in messages.
    pub fn read(path: &Path) -> Result<Self> {
        Table::read_expecting(path, TRAJECTORY_HEADER)
    }

    /// Reads and parses a file (`-`: standard input) whose header should look like `example`.
    pub fn read_expecting(path: &Path, example: &str) -> Result<Self> {
        let (label, text) = read_text(path)?;
        Table::parse_expecting(&text, &label, example)
    }

    /// Index of a column, if present.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Index of a column that must be present.
    pub fn require(&self, name: &str) -> Result<usize> {
        self.column(name).ok_or_else(|| {
            Error::invalid(format!(
                "{}:{}: header: missing column {name:?} (the header has: {})",
                self.label,
                self.header_line,
                self.columns.join(",")
            ))
        })
    }

    /// The number in column `col` of `row`, which must be present and finite.
    pub fn number(&self, row: &Row, col: usize) -> Result<f64> {
        self.optional_number(row, col)?.ok_or_else(|| {
            Error::invalid(format!(
                "{}:{}: {}: missing value",
                self.label, row.line, self.columns[col]
            ))
        })
    }

    /// The number in column `col` of `row`: `None` for an empty field, an error when it is
    /// not a finite number.
    pub fn optional_number(&self, row: &Row, col: usize) -> Result<Option<f64>> {
        let text = &row.fields[col];
        if text.is_empty() {
            return Ok(None);
        }
        let name = &self.columns[col];
        let why = match text.parse::<f64>() {
            Ok(v) if v.is_finite() => return Ok(Some(v)),
            Ok(_) => "is not a finite number",
            Err(_) => "is not a number",
        };
        Err(Error::invalid(format!(
            "{}:{}: {name}: {} {why}",
            self.label,
            row.line,
            compact_text(text)
        )))
    }

    /// The numbers in columns `cols` of `row`, all or none: `None` when every field is empty
    /// (a skipped row), an error naming the first empty column when only some are
    /// (`each` says whose pressure each column is, e.g. "section's").
    pub fn all_or_none(&self, row: &Row, cols: &[usize], each: &str) -> Result<Option<Vec<f64>>> {
        let mut values = Vec::with_capacity(cols.len());
        for &c in cols {
            values.push(self.optional_number(row, c)?);
        }
        match values.iter().filter(|v| v.is_some()).count() {
            0 => Ok(None),
            n if n == cols.len() => Ok(Some(values.into_iter().flatten().collect())),
            _ => {
                let missing = cols
                    .iter()
                    .zip(&values)
                    .find(|(_, v)| v.is_none())
                    .map(|(c, _)| self.columns[*c].as_str())
                    .unwrap_or("a pressure");
                Err(Error::invalid(format!(
                    "{}:{}: {missing}: missing value (give every {each} pressure, or none to skip the row)",
                    self.label, row.line
                )))
            }
        }
    }

    /// A non-negative payload in column `col` of `row` (`None` for an empty field).
    pub fn optional_payload(&self, row: &Row, col: Option<usize>) -> Result<Option<f64>> {
        let Some(c) = col else { return Ok(None) };
        let payload_kg = self.optional_number(row, c)?;
        if let Some(m) = payload_kg {
            if m < 0.0 {
                return Err(Error::invalid(format!(
                    "{}:{}: payload_kg: {} is negative (a mass hangs at the tip)",
                    self.label,
                    row.line,
                    crate::input::num(m)
                )));
            }
        }
        Ok(payload_kg)
    }
}

/// `n` and the noun, plural unless `n` is 1 ("1 point", "2 points", "0 rows"): the counts
/// of the crate's messages.
pub fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// A field for a message, quoted: in full up to 32 characters, else its start, an ellipsis
/// and its length (a 309-digit or 5000-character field is not echoed whole).
pub fn compact_text(text: &str) -> String {
    const MAX: usize = 32;
    let n = text.chars().count();
    if n <= MAX {
        format!("{text:?}")
    } else {
        let head: String = text.chars().take(24).collect();
        format!("{:?} ({n} characters)", format!("{head}…"))
    }
}

/// Quotes a CSV field when it holds a comma, a quote or leading/trailing blanks.
pub fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) || text.trim() != text {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_split_and_quote() {
        assert_eq!(split_fields("a, b ,c").unwrap(), ["a", "b", "c"]);
        assert_eq!(split_fields("1,,3").unwrap(), ["1", "", "3"]);
        assert_eq!(
            split_fields(r#"1, "x, ""y""" ,2"#).unwrap(),
            ["1", r#"x, "y""#, "2"]
        );
        assert!(split_fields(r#"1,"open"#).is_err());
        assert!(split_fields(r#"1,"a"b"#).is_err());
        let q = csv_field("unreachable: a, b");
        assert_eq!(split_fields(&q).unwrap(), ["unreachable: a, b"]);
    }

    #[test]
    fn tables_name_the_line_of_an_error() {
        let e = |text: &str| Table::parse(text, "t.csv").unwrap_err().message;
        assert!(e("x_m,y_m\n0.1,0.2,0.3\n").contains("t.csv:2: 3 fields"));
        assert!(e("# nothing\n").contains("no header"));
        assert!(e("x_m,x_m\n").contains("appears twice"));
        let t = Table::parse("\u{feff}a,b\n# c\n\n1,\n", "t.csv").unwrap();
        assert_eq!((t.header_line, t.rows[0].line), (1, 4));
        assert_eq!(t.optional_number(&t.rows[0], 1).unwrap(), None);
        assert!(t
            .number(&t.rows[0], 1)
            .unwrap_err()
            .message
            .contains("t.csv:4: b: missing"));
        let e = Table::parse_expecting("", "d.csv", "chamber,pressure_kpa").unwrap_err();
        assert!(e.message.ends_with("such as chamber,pressure_kpa)"), "{e}");
    }
}
