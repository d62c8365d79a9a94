//! A CSV held in memory with named columns: what `report` and `stats` read.

use anyhow::{Context, Result, ensure};
use std::path::{Path, PathBuf};

/// A CSV held in memory with named columns.
#[derive(Debug, Clone)]
pub struct Table {
    pub path: PathBuf,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn read(path: &Path) -> Result<Self> {
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_path(path)
            .with_context(|| format!("reading {}", path.display()))?;
        let header: Vec<String> = rd.headers()?.iter().map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (i, rec) in rd.records().enumerate() {
            let rec =
                rec.with_context(|| format!("{}: malformed row {}", path.display(), i + 2))?;
            rows.push(rec.iter().map(String::from).collect());
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    /// Index of column `name`; the error lists the columns there are.
    pub fn col(&self, name: &str) -> Result<usize> {
        self.header.iter().position(|h| h == name).with_context(|| {
            format!(
                "{} has no column `{name}`; its columns are: {}",
                self.path.display(),
                self.header.join(", ")
            )
        })
    }

    /// Column `c` of row `r` as a finite number.
    pub fn num(&self, r: usize, c: usize) -> Result<f64> {
        let v = &self.rows[r][c];
        let x: f64 = v.trim().parse().with_context(|| {
            format!(
                "{} row {}: column `{}` is {v:?}, not a number",
                self.path.display(),
                r + 2,
                self.header[c]
            )
        })?;
        ensure!(
            x.is_finite(),
            "{} row {}: column `{}` is not finite",
            self.path.display(),
            r + 2,
            self.header[c]
        );
        Ok(x)
    }
}
