//! `[[particles.file]]`: particles from a CSV file with a header row.
//!
//! Required columns x, y, z, d (m) and material (by name); optional vx, vy, vz (m/s) and
//! wx, wy, wz (rad/s), default 0. Any other column is an error, so a typo is not silently zero.
//! Lines starting with `#` are comments; fields are trimmed.

use super::ctx::Ctx;
use super::error::CaseError;
use super::materials::defined;
use super::model::{Material, ParticleSet, Vec3};
use super::origin::{Origin, Origins};
use super::raw::RawFile;
use super::validate::Res;
use std::io::Read;
use std::path::{Path, PathBuf};

const REQUIRED: [&str; 5] = ["x", "y", "z", "d", "material"];
const OPTIONAL: [&str; 6] = ["vx", "vy", "vz", "wx", "wy", "wz"];
const HEADER_HINT: &str = "the header row must name x,y,z,d,material and may add vx,vy,vz,wx,wy,wz";

/// The CSV's path resolved against the case folder; an error if there is no such file.
pub fn resolve(ctx: &Ctx, entry: usize, raw: &RawFile) -> Res<PathBuf> {
    let key = format!("particles.file[{entry}].path");
    let path = ctx.dir.join(&raw.path);
    if !path.is_file() {
        return Err(ctx
            .err(&key, format!("no such file: {}", path.display()))
            .hint("paths are relative to the folder of the case file"));
    }
    Ok(path)
}

/// Number of data rows (lines after the header), counted without keeping the file in memory.
pub fn count_rows(path: &Path) -> std::io::Result<u64> {
    let mut f = std::fs::File::open(path)?;
    let mut buf = vec![0u8; 1 << 16];
    let (mut lines, mut last) = (0u64, b'\n');
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        lines += buf[..n].iter().filter(|&&b| b == b'\n').count() as u64;
        last = buf[n - 1];
    }
    if last != b'\n' {
        lines += 1;
    }
    Ok(lines.saturating_sub(1))
}

/// Column positions of the header.
struct Columns {
    required: [usize; 5],
    optional: [Option<usize>; 6],
}

fn columns(path: &Path, entry: usize, header: &csv::StringRecord) -> Res<Columns> {
    let err = |msg: String| {
        CaseError::new(path, msg)
            .line(Some(1))
            .key(format!("particles.file[{entry}]"))
    };
    let mut required = [usize::MAX; 5];
    let mut optional = [None; 6];
    for (i, name) in header.iter().enumerate() {
        if let Some(r) = REQUIRED.iter().position(|&c| c == name) {
            if required[r] != usize::MAX {
                return Err(err("the column is listed twice".into()).column(name).hint(HEADER_HINT));
            }
            required[r] = i;
        } else if let Some(o) = OPTIONAL.iter().position(|&c| c == name) {
            if optional[o].is_some() {
                return Err(err("the column is listed twice".into()).column(name).hint(HEADER_HINT));
            }
            optional[o] = Some(i);
        } else {
            return Err(err("unknown column".into())
                .column(format!("\"{name}\""))
                .hint(format!("{HEADER_HINT} (units m, m/s, rad/s)")));
        }
    }
    if let Some(r) = required.iter().position(|&c| c == usize::MAX) {
        return Err(err(format!("the required column {} is missing", REQUIRED[r]))
            .column(REQUIRED[r])
            .hint(HEADER_HINT));
    }
    Ok(Columns { required, optional })
}

/// Reads every row into `out`; every bad row is an error naming file, line and column.
pub fn read(
    entry: usize,
    path: &Path,
    materials: &[Material],
    smallest_side: f64,
    out: &mut ParticleSet,
    origins: &mut Origins,
) -> Res<()> {
    let key = format!("particles.file[{entry}]");
    let io_err =
        |e: &dyn std::fmt::Display| CaseError::new(path, format!("cannot read the file: {e}")).key(key.clone());
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(path)
        .map_err(|e| io_err(&e))?;
    let header = reader.headers().map_err(|e| csv_error(path, &key, e))?.clone();
    if header.is_empty() || header.iter().all(str::is_empty) {
        return Err(CaseError::new(path, "the file is empty or has no header row")
            .line(Some(1))
            .key(key)
            .hint(HEADER_HINT));
    }
    let cols = columns(path, entry, &header)?;
    let mut record = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_error(path, &key, e)),
        }
        let line = record.position().map_or(0, |p| p.line() as usize);
        let field_err = |col: usize, msg: &str| {
            CaseError::new(path, msg)
                .line(Some(line))
                .key(key.clone())
                .column(header.get(col).unwrap_or("?"))
                .value(format!("\"{}\"", record.get(col).unwrap_or("")))
        };
        let number = |col: usize| -> Res<f64> {
            let text = record.get(col).unwrap_or("");
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(field_err(col, "is not a finite number").hint("write a finite number in SI units")),
                Err(_) => Err(field_err(col, "is not a number").hint("write a number in SI units, e.g. 0.001")),
            }
        };
        let optional = |o: usize| cols.optional[o].map_or(Ok(0.0), number);
        let [cx, cy, cz, cd, cm] = cols.required;
        let p = Vec3::new(number(cx)?, number(cy)?, number(cz)?);
        let d = number(cd)?;
        if d <= 0.0 {
            return Err(field_err(cd, "the diameter must be > 0").hint("a particle diameter in m, e.g. 0.001 for 1 mm"));
        }
        if d > smallest_side {
            return Err(field_err(
                cd,
                &format!("the diameter is larger than the smallest side of the domain box ({smallest_side} m)"),
            )
            .hint("diameters are in m: 1 mm = 0.001"));
        }
        let name = record.get(cm).unwrap_or("");
        let Some(m) = materials.iter().position(|m| m.name == name) else {
            return Err(field_err(cm, "unknown material").hint(format!("defined materials: {}", defined(materials))));
        };
        let v = Vec3::new(optional(0)?, optional(1)?, optional(2)?);
        let w = Vec3::new(optional(3)?, optional(4)?, optional(5)?);
        out.push(p, v, w, d, m as u16);
        origins.of.push(Origin::File { entry, line });
    }
    Ok(())
}

fn csv_error(path: &Path, key: &str, e: csv::Error) -> CaseError {
    let line = e.position().map(|p| p.line() as usize);
    let msg = match e.kind() {
        csv::ErrorKind::UnequalLengths { expected_len, len, .. } => {
            format!("the row has {len} fields but the header has {expected_len}")
        }
        csv::ErrorKind::Utf8 { .. } => "the row is not valid UTF-8".to_string(),
        _ => format!("cannot read the file: {e}"),
    };
    CaseError::new(path, msg)
        .line(line)
        .key(key)
        .hint("every row needs one value per header column, separated by commas")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_rows_with_and_without_final_newline() {
        let dir = std::env::temp_dir().join(format!("cfddem-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let a = dir.join("a.csv");
        std::fs::write(&a, "x,y\n1,2\n3,4\n").unwrap();
        assert_eq!(count_rows(&a).unwrap(), 2);
        std::fs::write(&a, "x,y\n1,2\n3,4").unwrap();
        assert_eq!(count_rows(&a).unwrap(), 2);
        std::fs::write(&a, "").unwrap();
        assert_eq!(count_rows(&a).unwrap(), 0);
        std::fs::remove_dir_all(&dir).ok();
    }
}
