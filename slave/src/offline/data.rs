//! Loading the CSV data sets the offline tools read, with errors that name the file, the
//! line and the column. Every value must be a finite number.

use std::path::{Path, PathBuf};

/// Why a data file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// The file could not be opened or read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// File named.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The file is not well-formed CSV at a line.
    #[error("{}:{line}: {reason}", path.display())]
    Malformed {
        /// File named.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// What the CSV reader said.
        reason: String,
    },
    /// A cell is not a finite number.
    #[error("{}:{line}: column {column} (`{name}`): `{value}` is not a finite number", path.display())]
    BadValue {
        /// File named.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// 1-based column.
        column: usize,
        /// Column name.
        name: String,
        /// The text found.
        value: String,
    },
    /// A column the method needs is not in the header.
    #[error("{}: missing column `{column}` (the header has: {available})", path.display())]
    MissingColumn {
        /// File named.
        path: PathBuf,
        /// Column wanted.
        column: String,
        /// Columns present.
        available: String,
    },
    /// The file has a header but no rows.
    #[error("{}: no data rows after the header", path.display())]
    Empty {
        /// File named.
        path: PathBuf,
    },
}

/// A numeric table read from a CSV with a header, stored by column.
#[derive(Debug, Clone)]
pub struct DataTable {
    path: PathBuf,
    header: Vec<String>,
    columns: Vec<Vec<f64>>,
    /// The 1-based file line of each row.
    lines: Vec<usize>,
}

/// The error of a malformed line of `path`.
fn malformed(path: &Path) -> impl Fn(csv::Error) -> DataError + '_ {
    move |e| DataError::Malformed {
        path: path.to_path_buf(),
        line: e.position().map_or(1, |p| p.line()),
        reason: e.to_string(),
    }
}

/// The value of a cell: a finite number, or the error naming its line and column.
fn number(path: &Path, line: u64, (c, name): (usize, &str), cell: &str) -> Result<f64, DataError> {
    cell.parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| DataError::BadValue {
            path: path.to_path_buf(),
            line,
            column: c + 1,
            name: name.to_string(),
            value: cell.to_string(),
        })
}

impl DataTable {
    /// Reads `path`; refuses malformed lines, ragged rows and non-finite values.
    pub fn load(path: &Path) -> Result<Self, DataError> {
        let file = std::fs::File::open(path).map_err(|source| DataError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(file);
        let malformed = malformed(path);
        let header: Vec<String> = reader
            .headers()
            .map_err(&malformed)?
            .iter()
            .map(String::from)
            .collect();
        let mut columns = vec![Vec::new(); header.len()];
        let mut lines = Vec::new();
        for record in reader.records() {
            let record = record.map_err(&malformed)?;
            let line = record.position().map_or(0, |p| p.line());
            lines.push(line as usize);
            for (c, cell) in record.iter().enumerate() {
                columns[c].push(number(path, line, (c, &header[c]), cell)?);
            }
        }
        if columns.first().is_none_or(|c| c.is_empty()) {
            return Err(DataError::Empty {
                path: path.to_path_buf(),
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            columns,
            lines,
        })
    }

    /// At most `n` rows, taken evenly over the table (every row when it has no more);
    /// [`DataTable::line_of`] still names the rows' lines in the file.
    pub fn thinned(&self, n: usize) -> Self {
        let rows = self.rows();
        if n >= rows || n == 0 {
            return self.clone();
        }
        let keep: Vec<usize> = (0..n).map(|k| k * rows / n).collect();
        Self {
            path: self.path.clone(),
            header: self.header.clone(),
            columns: self
                .columns
                .iter()
                .map(|c| keep.iter().map(|&i| c[i]).collect())
                .collect(),
            lines: keep.iter().map(|&i| self.lines[i]).collect(),
        }
    }

    /// The file it came from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The values of the named column.
    pub fn column(&self, name: &str) -> Result<&[f64], DataError> {
        let i =
            self.header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| DataError::MissingColumn {
                    path: self.path.clone(),
                    column: name.to_string(),
                    available: self.header.join(", "),
                })?;
        Ok(&self.columns[i])
    }

    /// Several columns at once, in the order asked.
    pub fn columns<const N: usize>(&self, names: [&str; N]) -> Result<[&[f64]; N], DataError> {
        let mut out: [&[f64]; N] = [&[]; N];
        for (slot, name) in out.iter_mut().zip(names) {
            *slot = self.column(name)?;
        }
        Ok(out)
    }

    /// 1-based file line of data row `row` (the header is line 1).
    pub fn line_of(&self, row: usize) -> usize {
        self.lines.get(row).copied().unwrap_or(row + 2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("teleop-data-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn reads_columns_by_name() {
        let p = write("ok.csv", "t,fx\n0,1.5\n0.01, 2.5\n");
        let t = DataTable::load(&p).unwrap();
        assert_eq!(t.rows(), 2);
        assert_eq!(t.column("fx").unwrap(), &[1.5, 2.5]);
        let [a, b] = t.columns(["fx", "t"]).unwrap();
        assert_eq!((a[1], b[1]), (2.5, 0.01));
    }

    #[test]
    fn nan_and_text_are_refused_with_line_and_column() {
        let p = write("nan.csv", "t,fx,fy\n0,1,2\n0.01,NaN,2\n");
        let e = DataTable::load(&p).unwrap_err().to_string();
        assert!(
            e.ends_with("nan.csv:3: column 2 (`fx`): `NaN` is not a finite number"),
            "{e}"
        );
        let p = write("txt.csv", "t,fx\n0,abc\n");
        assert!(DataTable::load(&p)
            .unwrap_err()
            .to_string()
            .contains(":2: column 2 (`fx`): `abc`"));
    }

    #[test]
    fn ragged_rows_missing_columns_and_empty_files_are_refused() {
        let p = write("ragged.csv", "t,fx\n0,1\n0.01\n");
        let e = DataTable::load(&p).unwrap_err().to_string();
        assert!(e.contains("ragged.csv:3:"), "{e}");
        let p = write("cols.csv", "t,fx\n0,1\n");
        let e = DataTable::load(&p)
            .unwrap()
            .column("fz")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("missing column `fz`") && e.contains("t, fx"),
            "{e}"
        );
        let p = write("empty.csv", "t,fx\n");
        assert!(matches!(DataTable::load(&p), Err(DataError::Empty { .. })));
        assert!(matches!(
            DataTable::load(Path::new("/nonexistent.csv")),
            Err(DataError::Read { .. })
        ));
    }
}
