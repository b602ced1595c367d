//! The summary of a sweep's variant lines: per figure the worst variant, p50 and p99; the
//! failures and the faulted runs; and, per figure, an SVG of the figure against each varied
//! path with the worst variant marked.

use serde_json::{Value, json};
use std::fmt::Write as _;

/// A summarised figure's key and direction (`max`: larger is worse).
pub struct FigureSpec {
    /// The report key, dotted.
    pub key: String,
    /// Whether the worst is the largest.
    pub larger_is_worse: bool,
}

/// `key` (dotted) in `report`; through an array, the worst over its entries.
pub fn figure(report: &Value, key: &str, larger_is_worse: bool) -> Option<f64> {
    let mut parts = key.splitn(2, '.');
    let head = parts.next()?;
    let rest = parts.next();
    let v = report.get(head)?;
    match (v, rest) {
        (Value::Array(a), Some(rest)) => {
            let xs = a.iter().filter_map(|e| figure(e, rest, larger_is_worse));
            if larger_is_worse {
                xs.reduce(f64::max)
            } else {
                xs.reduce(f64::min)
            }
        }
        (_, Some(rest)) => figure(v, rest, larger_is_worse),
        (v, None) => v.as_f64(),
    }
}

/// The summary of `lines` (index order) as JSON.
pub fn summarise(lines: &[Value], figures: &[FigureSpec], total: usize) -> Value {
    let failures: Vec<Value> = lines
        .iter()
        .filter(|l| !l["error"].is_null())
        .map(|l| json!({"index": l["index"], "error": l["error"], "rerun": l["rerun"]}))
        .collect();
    let faulted: Vec<Value> = lines
        .iter()
        .filter(|l| l["report"]["faulted"].as_bool() == Some(true))
        .map(|l| json!({"index": l["index"], "faults": l["report"]["faults"], "rerun": l["rerun"]}))
        .collect();
    let per_figure: Vec<Value> = figures
        .iter()
        .map(|f| {
            let mut xs: Vec<(f64, &Value)> = lines
                .iter()
                .filter_map(|l| figure(&l["report"], &f.key, f.larger_is_worse).map(|x| (x, l)))
                .collect();
            if xs.is_empty() {
                return json!({"key": f.key, "variants": 0});
            }
            xs.sort_by(|a, b| a.0.total_cmp(&b.0));
            let q = |p: f64| {
                let i = (p * (xs.len() - 1) as f64).round() as usize;
                xs[if f.larger_is_worse { i } else { xs.len() - 1 - i }].0
            };
            let worst = if f.larger_is_worse { xs[xs.len() - 1] } else { xs[0] };
            json!({
                "key": f.key,
                "worst_is": if f.larger_is_worse { "max" } else { "min" },
                "variants": xs.len(),
                "worst": worst.0,
                "worst_variant": worst.1["index"],
                "worst_values": worst.1["values"],
                "worst_rerun": worst.1["rerun"],
                "p50": q(0.5),
                "p99": q(0.99),
            })
        })
        .collect();
    json!({
        "variants": total,
        "ran": lines.len(),
        "failures": failures,
        "faulted": faulted,
        "figures": per_figure,
    })
}

/// The summary as text for the terminal and the README.
pub fn text(summary: &Value) -> String {
    let mut s = format!(
        "{} of {} variants ran; {} failed, {} faulted\n",
        summary["ran"],
        summary["variants"],
        summary["failures"].as_array().map_or(0, |a| a.len()),
        summary["faulted"].as_array().map_or(0, |a| a.len()),
    );
    for f in summary["figures"].as_array().into_iter().flatten() {
        if f["variants"].as_u64() == Some(0) {
            let _ = writeln!(s, "  {}: in no report", f["key"].as_str().unwrap_or(""));
            continue;
        }
        let _ = writeln!(
            s,
            "  {:<36} worst ({}) {:.3e} in variant {} {}; p50 {:.3e}, p99 {:.3e}",
            f["key"].as_str().unwrap_or(""),
            f["worst_is"].as_str().unwrap_or(""),
            f["worst"].as_f64().unwrap_or(f64::NAN),
            f["worst_variant"],
            f["worst_values"],
            f["p50"].as_f64().unwrap_or(f64::NAN),
            f["p99"].as_f64().unwrap_or(f64::NAN),
        );
        let _ = writeln!(s, "    rerun: {}", f["worst_rerun"].as_str().unwrap_or(""));
    }
    for e in summary["failures"].as_array().into_iter().flatten().take(10) {
        let _ = writeln!(
            s,
            "  failed: variant {}: {}",
            e["index"],
            e["error"].as_str().unwrap_or("")
        );
    }
    s
}

/// An SVG of figure `f` against each varied numeric path (one panel each), the worst variant
/// in red.
pub fn svg(lines: &[Value], f: &FigureSpec, paths: &[String]) -> String {
    let (w, h, pad) = (360.0, 240.0, 44.0);
    let numeric: Vec<&String> = paths
        .iter()
        .filter(|p| lines.iter().any(|l| l["values"][p.as_str()].is_number()))
        .collect();
    let panels = numeric.len().max(1);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
        w * panels as f64,
        h
    );
    let points: Vec<(f64, &Value)> = lines
        .iter()
        .filter_map(|l| figure(&l["report"], &f.key, f.larger_is_worse).map(|y| (y, l)))
        .collect();
    let worst = points
        .iter()
        .map(|(y, l)| (*y, l["index"].as_u64()))
        .reduce(|a, b| {
            if (b.0 > a.0) == f.larger_is_worse && b.0 != a.0 {
                b
            } else {
                a
            }
        })
        .and_then(|(_, i)| i);
    let (y0, y1) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (y, _)| {
            (a.min(*y), b.max(*y))
        });
    // Over more than two decades of positive values, a logarithmic axis.
    let log = y0 > 0.0 && y1 / y0 > 100.0;
    let tr = |y: f64| if log { y.log10() } else { y };
    let untr = |y: f64| if log { 10f64.powf(y) } else { y };
    let (y0, y1) = (tr(y0), tr(y1));
    let (y0, y1) = if y1 > y0 { (y0, y1) } else { (y0 - 1.0, y0 + 1.0) };
    for (k, path) in numeric.iter().enumerate() {
        let ox = w * k as f64;
        let xs: Vec<f64> = points
            .iter()
            .filter_map(|(_, l)| l["values"][path.as_str()].as_f64())
            .collect();
        let (x0, x1) = xs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
        let (x0, x1) = if x1 > x0 { (x0, x1) } else { (x0 - 1.0, x0 + 1.0) };
        let px = |x: f64| ox + pad + (x - x0) / (x1 - x0) * (w - 1.5 * pad);
        let py = |y: f64| h - pad - (tr(y) - y0) / (y1 - y0) * (h - 1.5 * pad);
        let _ = writeln!(
            s,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#888\"/>",
            ox + pad,
            pad / 2.0,
            w - 1.5 * pad,
            h - 1.5 * pad
        );
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{path}</text>",
            ox + w / 2.0,
            h - 8.0
        );
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\">{:.3e}</text><text x=\"{}\" y=\"{}\">{:.3e}</text>",
            ox + 2.0,
            pad / 2.0 + 10.0,
            untr(y1),
            ox + 2.0,
            h - pad,
            untr(y0)
        );
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\">{:.3}</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.3}</text>",
            ox + pad,
            h - pad + 14.0,
            x0,
            ox + w - pad / 2.0,
            h - pad + 14.0,
            x1
        );
        for (y, l) in &points {
            let Some(x) = l["values"][path.as_str()].as_f64() else {
                continue;
            };
            let red = l["index"].as_u64() == worst;
            let _ = writeln!(
                s,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{}\" fill=\"{}\" fill-opacity=\"0.7\"/>",
                px(x),
                py(*y),
                if red { 4 } else { 2 },
                if red { "#d62728" } else { "#1f77b4" }
            );
        }
    }
    let _ = writeln!(
        s,
        "<text x=\"6\" y=\"12\">{}{} (worst in red)</text>\n</svg>",
        f.key,
        if log { ", log scale" } else { "" }
    );
    s
}
