//! Tables of [`Measurement`]s: flat CSV (one row per measurement, every figure a column), the
//! aligned text table `compare` prints, and markdown tables for the reports.
//!
//! CSV numbers are written with Rust's shortest round-trip formatting; `inf` and `NaN` are
//! written as such (both parse back as `f64`).

use super::Measurement;

/// The CSV columns, in order.
pub const CSV_COLUMNS: &[&str] = &[
    "scene",
    "filter",
    "width",
    "height",
    "spec",
    "name",
    "family",
    "label",
    "repeats",
    "time_median_s",
    "time_min_s",
    "time_max_s",
    "time_vs_point",
    "bytes_per_pixel",
    "samples",
    "fragments",
    "overflows",
    "rmse",
    "psnr_db",
    "max_abs",
    "edge_rmse",
    "edge_max_abs",
    "energy_relative",
    "ssim",
    "host",
    "threads",
];

/// A measurement's CSV fields, in [`CSV_COLUMNS`] order.
pub fn csv_fields(m: &Measurement) -> Vec<String> {
    vec![
        m.scene.clone(),
        m.filter.clone(),
        m.width.to_string(),
        m.height.to_string(),
        m.spec.clone(),
        m.name.clone(),
        m.family.clone(),
        m.label.clone(),
        m.repeats.to_string(),
        m.time_median_s.to_string(),
        m.time_min_s.to_string(),
        m.time_max_s.to_string(),
        m.time_vs_point.to_string(),
        m.bytes_per_pixel.to_string(),
        m.samples.to_string(),
        m.fragments.to_string(),
        m.overflows.to_string(),
        m.rmse.to_string(),
        m.psnr_db.to_string(),
        m.max_abs.to_string(),
        m.edge_rmse.to_string(),
        m.edge_max_abs.to_string(),
        m.energy_relative.to_string(),
        m.ssim.to_string(),
        m.host.clone(),
        m.threads.to_string(),
    ]
}

/// One CSV field, quoted when it holds a comma, a quote or a line break.
pub fn csv_escape(field: &str) -> String {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_string()
    }
}

/// A CSV document: header line and one line per row.
pub fn csv<R: AsRef<[String]>>(header: &[&str], rows: &[R]) -> String {
    let mut out = header.join(",");
    out.push('\n');
    for row in rows {
        let line: Vec<String> = row.as_ref().iter().map(|f| csv_escape(f)).collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}

/// The measurements as CSV with [`CSV_COLUMNS`].
pub fn measurements_csv(rows: &[Measurement]) -> String {
    let fields: Vec<Vec<String>> = rows.iter().map(csv_fields).collect();
    csv(CSV_COLUMNS, &fields)
}

/// A text table with columns padded to their widest cell (numbers right-aligned).
pub fn text_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let n = header.len();
    let mut width: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (i, c) in r.iter().enumerate().take(n) {
            width[i] = width[i].max(c.chars().count());
        }
    }
    let numeric = |s: &str| {
        let unit = s
            .strip_suffix('x')
            .or_else(|| s.strip_suffix('%'))
            .unwrap_or(s);
        unit.parse::<f64>().is_ok()
    };
    let line = |cells: Vec<&str>| {
        let padded: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(i, c)| {
                if numeric(c) {
                    format!("{c:>w$}", w = width[i])
                } else {
                    format!("{c:<w$}", w = width[i])
                }
            })
            .collect();
        padded.join("  ").trim_end().to_string()
    };
    let mut out = line(header.to_vec());
    out.push('\n');
    out.push_str(
        &width
            .iter()
            .map(|&w| "-".repeat(w))
            .collect::<Vec<_>>()
            .join("  "),
    );
    out.push('\n');
    for r in rows {
        out.push_str(&line(r.iter().map(String::as_str).collect()));
        out.push('\n');
    }
    out
}

/// A markdown table.
pub fn markdown_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = format!("| {} |\n", header.join(" | "));
    out.push_str(&format!(
        "|{}\n",
        header.iter().map(|_| " --- |").collect::<String>()
    ));
    for r in rows {
        let cells: Vec<String> = r.iter().map(|c| c.replace('|', "\\|")).collect();
        out.push_str(&format!("| {} |\n", cells.join(" | ")));
    }
    out
}

/// A number with 3 significant digits, in plain or scientific notation as fits.
pub fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.2e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_quotes_only_when_needed() {
        assert_eq!(csv_escape("plain"), "plain");
        assert_eq!(csv_escape("a,b"), "\"a,b\"");
        assert_eq!(csv_escape("say \"hi\""), "\"say \"\"hi\"\"\"");
        let doc = csv(&["a", "b"], &[vec!["1".to_string(), "x,y".to_string()]]);
        assert_eq!(doc, "a,b\n1,\"x,y\"\n");
    }

    #[test]
    fn numbers_keep_three_digits() {
        assert_eq!(sig3(0.012345), "0.0123");
        assert_eq!(sig3(123.45), "123");
        assert_eq!(sig3(1.5), "1.50");
        assert_eq!(sig3(2.5e-6), "2.50e-6");
        assert_eq!(sig3(0.0), "0");
        assert_eq!(sig3(f64::INFINITY), "inf");
    }

    #[test]
    fn text_tables_align() {
        let t = text_table(
            &["method", "rmse"],
            &[
                vec!["point".into(), "0.5".into()],
                vec!["scanline".into(), "0.01".into()],
            ],
        );
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[0], "method    rmse");
        assert_eq!(lines[2], "point      0.5");
        assert_eq!(lines[3], "scanline  0.01");
    }
}
