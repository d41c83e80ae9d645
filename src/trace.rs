//! Recorded torque traces on disk: CSV with a header row, or MATLAB level-5 `.mat` (what the
//! B&R Automation Studio trace saves: one vector per channel).
//!
//! Reading picks one torque channel and, optionally, a channel of segment-boundary flags
//! (0/1, 1 on the first sample of a new cam segment) and an `ideal` channel (plots only).
//! Every problem is a [`TraceError`] whose text names the file, the line and the column, so
//! the command line can print it as one line.
//!
//! Writing ([`write_csv`], [`write_mat`]) produces the same layout the reader expects:
//! columns / variables `torque`, `boundary`, `ideal`. `.mat` files are written uncompressed,
//! level 5, each variable an N x 1 double matrix.

use std::fmt;
use std::path::Path;

/// A trace read from disk.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedTrace {
    /// The torque samples.
    pub torque: Vec<f64>,
    /// Segment-boundary flags (all FALSE when the file has none).
    pub boundary: Vec<bool>,
    /// The ideal torque, when the file has a channel named `ideal` (simulated traces).
    pub ideal: Option<Vec<f64>>,
    /// The torque channel's name (the CSV header cell or the `.mat` variable).
    pub column: String,
    /// The boundary channel's name, if one was used.
    pub boundary_column: Option<String>,
}

/// What is wrong with a trace file; the text is one line for the user.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceError(pub String);

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TraceError {}

/// The file formats by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Comma- (or semicolon- or tab-) separated values with a header row.
    Csv,
    /// MATLAB level 5.
    Mat,
}

impl Format {
    /// `.mat` (any case) is MATLAB, everything else CSV.
    pub fn of(path: &Path) -> Format {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("mat") => Format::Mat,
            _ => Format::Csv,
        }
    }
}

/// Default name of the boundary channel, used when it exists and none was chosen.
pub const BOUNDARY_NAME: &str = "boundary";
/// Name of the ideal-torque channel written by `camgen simulate --out`.
pub const IDEAL_NAME: &str = "ideal";

/// Reads a trace. `column` picks the torque channel by name or (CSV only) 0-based index;
/// default: the first numeric column / variable other than `boundary` and `ideal`.
/// `boundary_column` likewise; default: the channel named `boundary` if there is one.
pub fn read_trace(
    path: &Path,
    column: Option<&str>,
    boundary_column: Option<&str>,
) -> Result<RecordedTrace, TraceError> {
    let bytes = std::fs::read(path)
        .map_err(|e| TraceError(format!("cannot read {}: {e}", path.display())))?;
    if bytes.is_empty() {
        return Err(TraceError(format!("{} is empty", path.display())));
    }
    let channels = match Format::of(path) {
        Format::Csv => Channels::from_csv(path, &bytes)?,
        Format::Mat => Channels::from_mat(path, &bytes)?,
    };
    channels.select(path, column, boundary_column)
}

/// All channels of a file, by name, in file order (values not yet checked for finiteness).
struct Channels {
    names: Vec<String>,
    /// Per channel: the values, or the first cell that is not a number (line, text).
    values: Vec<Result<Vec<f64>, (usize, String)>>,
    /// Per channel: its first value is a number (a numeric column, perhaps with a bad cell).
    first_numeric: Vec<bool>,
    /// CSV: line numbers are meaningful (1-based, the header is line 1).
    csv: bool,
}

impl Channels {
    fn from_csv(path: &Path, bytes: &[u8]) -> Result<Channels, TraceError> {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| TraceError(format!("{}: not a UTF-8 text file", path.display())))?;
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(TraceError(format!("{} is empty", path.display())));
        };
        let sep = if header.contains(',') {
            ','
        } else if header.contains(';') {
            ';'
        } else if header.contains('\t') {
            '\t'
        } else {
            ','
        };
        let names: Vec<String> = header.split(sep).map(unquote).collect();
        let mut values: Vec<Result<Vec<f64>, (usize, String)>> =
            names.iter().map(|_| Ok(Vec::new())).collect();
        let mut rows = 0usize;
        let mut first_numeric = vec![false; names.len()];
        for (i, line) in lines {
            let lineno = i + 1;
            let cells: Vec<&str> = line.split(sep).collect();
            if cells.len() != names.len() {
                return Err(TraceError(format!(
                    "{} line {lineno}: {} cells, but the header has {} columns",
                    path.display(),
                    cells.len(),
                    names.len()
                )));
            }
            for (c, cell) in cells.iter().enumerate() {
                if let Ok(v) = &mut values[c] {
                    let s = unquote(cell);
                    if rows == 0 {
                        first_numeric[c] = parse_number(&s).is_some();
                    }
                    match parse_number(&s) {
                        Some(x) => v.push(x),
                        None => values[c] = Err((lineno, s)),
                    }
                }
            }
            rows += 1;
        }
        if rows == 0 {
            return Err(TraceError(format!(
                "{} has a header row but no samples",
                path.display()
            )));
        }
        Ok(Channels {
            names,
            values,
            first_numeric,
            csv: true,
        })
    }

    fn from_mat(path: &Path, bytes: &[u8]) -> Result<Channels, TraceError> {
        let mat = matfile::MatFile::parse(bytes).map_err(|e| {
            TraceError(format!(
                "{}: not a readable MATLAB level-5 .mat file ({e})",
                path.display()
            ))
        })?;
        let mut names = Vec::new();
        let mut values = Vec::new();
        for a in mat.arrays() {
            let size = a.size();
            let count: usize = size.iter().product();
            let is_vector = size.iter().filter(|&&d| d != 1).count() <= 1;
            let data = if is_vector {
                numeric_f64(a.data())
            } else {
                None
            };
            names.push(a.name().to_string());
            values.push(match data {
                Some(v) if v.len() == count => Ok(v),
                _ => Err((0, format!("{size:?} {}", kind_name(a.data())))),
            });
        }
        if names.is_empty() {
            return Err(TraceError(format!(
                "{} holds no numeric variable",
                path.display()
            )));
        }
        Ok(Channels {
            first_numeric: values.iter().map(|v| v.is_ok()).collect(),
            names,
            values,
            csv: false,
        })
    }

    fn listing(&self) -> String {
        self.names.join(", ")
    }

    /// The index of a channel chosen by name (or CSV index).
    fn find(&self, path: &Path, what: &str, key: &str) -> Result<usize, TraceError> {
        if let Some(i) = self.names.iter().position(|n| n == key) {
            return Ok(i);
        }
        if self.csv
            && let Ok(i) = key.parse::<usize>()
        {
            if i < self.names.len() {
                return Ok(i);
            }
            return Err(TraceError(format!(
                "{} has no {what} {i}: it has {} columns (0..={}): {}",
                path.display(),
                self.names.len(),
                self.names.len() - 1,
                self.listing()
            )));
        }
        let noun = if self.csv { "column" } else { "variable" };
        Err(TraceError(format!(
            "{} has no {noun} '{key}'; it has: {}",
            path.display(),
            self.listing()
        )))
    }

    /// The values of channel `i`, all finite, or an error naming the cell.
    fn numbers(&self, path: &Path, i: usize) -> Result<&[f64], TraceError> {
        let name = &self.names[i];
        match &self.values[i] {
            Ok(v) => {
                if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                    let at = if self.csv {
                        format!("line {}", k + 2)
                    } else {
                        format!("element {k} (0-based)")
                    };
                    return Err(TraceError(format!(
                        "{} {at}, column '{name}': {} is not a finite number",
                        path.display(),
                        v[k]
                    )));
                }
                if v.is_empty() {
                    return Err(TraceError(format!(
                        "{}: '{name}' has no samples",
                        path.display()
                    )));
                }
                Ok(v)
            }
            Err((line, cell)) if self.csv => Err(TraceError(format!(
                "{} line {line}, column '{name}': '{cell}' is not a number",
                path.display()
            ))),
            Err((_, what)) => Err(TraceError(format!(
                "{}: variable '{name}' is a {what}, not a numeric vector",
                path.display()
            ))),
        }
    }

    fn select(
        self,
        path: &Path,
        column: Option<&str>,
        boundary_column: Option<&str>,
    ) -> Result<RecordedTrace, TraceError> {
        let aux = |n: &str| n == BOUNDARY_NAME || n == IDEAL_NAME;
        let ti = match column {
            Some(key) => self.find(path, "column", key)?,
            None => {
                let noun = if self.csv { "column" } else { "variable" };
                // The first column whose first value is a number (a bad cell further down is
                // then reported as such).
                let first = (0..self.names.len())
                    .find(|&i| self.first_numeric[i] && !aux(&self.names[i]))
                    .or_else(|| (0..self.names.len()).find(|&i| self.first_numeric[i]));
                match first {
                    Some(i) => i,
                    None => {
                        return Err(TraceError(format!(
                            "{} has no numeric {noun}; it has: {}",
                            path.display(),
                            self.listing()
                        )));
                    }
                }
            }
        };
        let torque = self.numbers(path, ti)?.to_vec();
        let bi = match boundary_column {
            Some(key) => Some(self.find(path, "column", key)?),
            None => self.names.iter().position(|n| n == BOUNDARY_NAME),
        }
        .filter(|&i| i != ti);
        let boundary = match bi {
            Some(i) => {
                let v = self.numbers(path, i)?;
                if v.len() != torque.len() {
                    return Err(TraceError(format!(
                        "{}: '{}' has {} samples but '{}' has {}",
                        path.display(),
                        self.names[i],
                        v.len(),
                        self.names[ti],
                        torque.len()
                    )));
                }
                let mut flags = Vec::with_capacity(v.len());
                for (k, &x) in v.iter().enumerate() {
                    if x != 0.0 && x != 1.0 {
                        let at = if self.csv {
                            format!("line {}", k + 2)
                        } else {
                            format!("element {k} (0-based)")
                        };
                        return Err(TraceError(format!(
                            "{} {at}, column '{}': boundary flags must be 0 or 1, got {x}",
                            path.display(),
                            self.names[i]
                        )));
                    }
                    flags.push(x == 1.0);
                }
                flags
            }
            None => vec![false; torque.len()],
        };
        let ideal = self
            .names
            .iter()
            .position(|n| n == IDEAL_NAME)
            .filter(|&i| i != ti)
            .and_then(|i| self.values[i].as_ref().ok())
            .filter(|v| v.len() == torque.len())
            .cloned();
        Ok(RecordedTrace {
            torque,
            boundary,
            ideal,
            column: self.names[ti].clone(),
            boundary_column: bi.map(|i| self.names[i].clone()),
        })
    }
}

fn unquote(s: &str) -> String {
    let t = s.trim();
    t.strip_prefix('"')
        .and_then(|x| x.strip_suffix('"'))
        .unwrap_or(t)
        .to_string()
}

/// A number as Rust parses it (`1e-3`, `-0.5`, `nan`, `inf`); NaN and inf are caught later with
/// a message of their own.
fn parse_number(s: &str) -> Option<f64> {
    s.parse::<f64>().ok()
}

fn numeric_f64(d: &matfile::NumericData) -> Option<Vec<f64>> {
    use matfile::NumericData as N;
    fn conv<T: Copy + Into<f64>>(v: &[T]) -> Vec<f64> {
        v.iter().map(|&x| x.into()).collect()
    }
    Some(match d {
        N::Double { real, .. } => real.clone(),
        N::Single { real, .. } => conv(real),
        N::Int8 { real, .. } => conv(real),
        N::UInt8 { real, .. } => conv(real),
        N::Int16 { real, .. } => conv(real),
        N::UInt16 { real, .. } => conv(real),
        N::Int32 { real, .. } => conv(real),
        N::UInt32 { real, .. } => conv(real),
        N::Int64 { real, .. } => real.iter().map(|&x| x as f64).collect(),
        N::UInt64 { real, .. } => real.iter().map(|&x| x as f64).collect(),
    })
}

fn kind_name(d: &matfile::NumericData) -> &'static str {
    use matfile::NumericData as N;
    match d {
        N::Double { .. } => "double matrix",
        N::Single { .. } => "single matrix",
        _ => "integer matrix",
    }
}

/// The CSV text of a trace: header `torque,boundary,ideal`, values in shortest round-trip form
/// (so reading them back gives the same bits), flags as 0/1.
pub fn csv_text(torque: &[f64], boundary: &[bool], ideal: &[f64]) -> String {
    use std::fmt::Write;
    let mut out = String::with_capacity(torque.len() * 48);
    out.push_str("torque,boundary,ideal\n");
    for ((t, b), i) in torque.iter().zip(boundary).zip(ideal) {
        let _ = writeln!(out, "{t:?},{},{i:?}", *b as u8);
    }
    out
}

/// A MATLAB level-5 file (uncompressed, little-endian) holding each `(name, values)` as an
/// N x 1 double matrix.
pub fn mat_bytes(vars: &[(&str, &[f64])]) -> Vec<u8> {
    const MI_INT8: u32 = 1;
    const MI_INT32: u32 = 5;
    const MI_UINT32: u32 = 6;
    const MI_DOUBLE: u32 = 9;
    const MI_MATRIX: u32 = 14;
    const MX_DOUBLE_CLASS: u32 = 6;
    fn tag(out: &mut Vec<u8>, ty: u32, len: usize) {
        out.extend_from_slice(&ty.to_le_bytes());
        out.extend_from_slice(&(len as u32).to_le_bytes());
    }
    fn pad8(out: &mut Vec<u8>) {
        while !out.len().is_multiple_of(8) {
            out.push(0);
        }
    }
    let mut out = Vec::new();
    let mut header = format!(
        "MATLAB 5.0 MAT-file, Platform: camgen, Created by: camgen {}",
        env!("CARGO_PKG_VERSION")
    )
    .into_bytes();
    header.resize(116, b' ');
    out.extend_from_slice(&header);
    out.extend_from_slice(&[0u8; 8]); // no subsystem data
    out.extend_from_slice(&0x0100u16.to_le_bytes());
    out.extend_from_slice(b"IM");
    for (name, values) in vars {
        let mut body = Vec::new();
        tag(&mut body, MI_UINT32, 8);
        body.extend_from_slice(&MX_DOUBLE_CLASS.to_le_bytes());
        body.extend_from_slice(&0u32.to_le_bytes());
        tag(&mut body, MI_INT32, 8);
        body.extend_from_slice(&(values.len() as i32).to_le_bytes());
        body.extend_from_slice(&1i32.to_le_bytes());
        tag(&mut body, MI_INT8, name.len());
        body.extend_from_slice(name.as_bytes());
        pad8(&mut body);
        tag(&mut body, MI_DOUBLE, values.len() * 8);
        for v in values.iter() {
            body.extend_from_slice(&v.to_le_bytes());
        }
        pad8(&mut body);
        tag(&mut out, MI_MATRIX, body.len());
        out.extend_from_slice(&body);
    }
    out
}

/// The bytes of a trace file in the format its extension says.
pub fn trace_bytes(path: &Path, torque: &[f64], boundary: &[bool], ideal: &[f64]) -> Vec<u8> {
    match Format::of(path) {
        Format::Csv => csv_text(torque, boundary, ideal).into_bytes(),
        Format::Mat => {
            let flags: Vec<f64> = boundary.iter().map(|&b| b as u8 as f64).collect();
            mat_bytes(&[("torque", torque), ("boundary", &flags), ("ideal", ideal)])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mat_round_trip_through_matfile() {
        let t = [1.5, -2.25, 1e-300, 3.0];
        let b = [0.0, 1.0, 0.0, 0.0];
        let bytes = mat_bytes(&[("torque", &t), ("b", &b)]);
        let m = matfile::MatFile::parse(&bytes[..]).unwrap();
        let a = m.find_by_name("torque").unwrap();
        assert_eq!(a.size(), &vec![4, 1]);
        assert_eq!(numeric_f64(a.data()).unwrap(), t.to_vec());
        assert_eq!(
            numeric_f64(m.find_by_name("b").unwrap().data()).unwrap(),
            b.to_vec()
        );
    }

    #[test]
    fn csv_values_round_trip_exactly() {
        let t = [0.1 + 0.2, -1e-17, 12345.678];
        let text = csv_text(&t, &[false, true, false], &[0.0, 1.0, 2.0]);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        std::fs::write(&p, text).unwrap();
        let r = read_trace(&p, None, None).unwrap();
        assert_eq!(r.torque, t.to_vec());
        assert_eq!(r.boundary, vec![false, true, false]);
        assert_eq!(r.column, "torque");
        assert_eq!(r.ideal, Some(vec![0.0, 1.0, 2.0]));
    }
}
