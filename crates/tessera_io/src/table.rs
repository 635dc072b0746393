//! CSV tables kept in memory and written whole (atomically) at each flush, so
//! that the file on disk is always complete; a resumed run reads its table back
//! and keeps the rows up to its checkpoint.

use std::{io, path::Path};

use crate::write_atomic;

/// A CSV table with a fixed header.
///
/// ```
/// let mut t = tessera_io::Table::new(&["time_s", "wall", "force_x_N"]);
/// t.push(vec!["0.5".into(), "top, left".into(), "1e-9".into()]);
/// assert_eq!(t.to_csv(), "time_s,wall,force_x_N\n0.5,\"top, left\",1e-9\n");
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table.
    pub fn new(header: &[&str]) -> Self {
        Self { header: header.iter().map(|s| s.to_string()).collect(), rows: Vec::new() }
    }

    /// The header.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Rows so far.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether no row was added.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The rows.
    pub fn rows(&self) -> &[Vec<String>] {
        &self.rows
    }

    /// Appends a row (one field per header column).
    pub fn push(&mut self, row: Vec<String>) {
        debug_assert_eq!(row.len(), self.header.len());
        self.rows.push(row);
    }

    /// Keeps the first `n` rows.
    pub fn truncate(&mut self, n: usize) {
        self.rows.truncate(n);
    }

    /// The table as CSV text.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let _ = w.write_record(&self.header);
        for r in &self.rows {
            let _ = w.write_record(r);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }

    /// Writes the table to `path` atomically.
    pub fn write(&self, path: &Path) -> io::Result<()> {
        write_atomic(path, self.to_csv().as_bytes())
    }

    /// Reads a table written by [`Table::write`]; its header must equal `header`.
    pub fn read(path: &Path, header: &[&str]) -> io::Result<Self> {
        let mut r = csv::Reader::from_path(path).map_err(io::Error::other)?;
        let found: Vec<String> = r.headers().map_err(io::Error::other)?.iter().map(String::from).collect();
        if found != header {
            return Err(io::Error::other(format!("{}: unexpected header {found:?}", path.display())));
        }
        let mut table = Self::new(header);
        for rec in r.records() {
            table.rows.push(rec.map_err(io::Error::other)?.iter().map(String::from).collect());
        }
        Ok(table)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_through_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.csv");
        let mut t = Table::new(&["a", "b"]);
        t.push(vec!["1".into(), "x\"y".into()]);
        t.write(&path).unwrap();
        assert_eq!(Table::read(&path, &["a", "b"]).unwrap(), t);
        assert!(Table::read(&path, &["a"]).is_err());
    }
}
