//! `sweep query`: SQL on a read-only connection (SQLite refuses any write).

use std::io::Write;
use std::path::PathBuf;

use crate::store::query::{Cell, QueryError, UserQuery};
use crate::store::Store;
use clap::{Args, ValueEnum};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Table,
    Csv,
    Json,
}

#[derive(Debug, Args)]
pub struct QueryArgs {
    /// The SQL to run, e.g. "SELECT * FROM progress".
    pub sql: String,
    /// Database (default: the most recently written results/*.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

fn text(v: &Cell) -> String {
    match *v {
        Cell::Null => String::new(),
        Cell::Integer(i) => i.to_string(),
        Cell::Real(f) => f.to_string(),
        Cell::Text(t) => String::from_utf8_lossy(t).into_owned(),
        Cell::Blob(n) => format!("<{n} bytes>"),
    }
}

fn json(v: &Cell) -> serde_json::Value {
    match *v {
        Cell::Null => serde_json::Value::Null,
        Cell::Integer(i) => i.into(),
        Cell::Real(f) => {
            serde_json::Number::from_f64(f).map_or(serde_json::Value::Null, Into::into)
        }
        Cell::Text(t) => String::from_utf8_lossy(t).into_owned().into(),
        Cell::Blob(n) => format!("<{n} bytes>").into(),
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

pub fn run(args: &QueryArgs) -> anyhow::Result<()> {
    let db = super::resolve_db(&args.db)?;
    let store = Store::open_read_only(&db)?;
    let query = store.user_query(&args.sql).map_err(explain)?;
    let mut out = std::io::stdout().lock();
    match args.format {
        Format::Csv => write_csv(&mut out, query),
        Format::Json => write_json(&mut out, query),
        Format::Table => write_table(&mut out, query),
    }
}

/// The store's error as the command's; an output error stays an I/O error,
/// so that a closed stdout (`sweep query … | head`) ends the command quietly.
fn explain(e: QueryError) -> anyhow::Error {
    match e {
        QueryError::Output(io) => io.into(),
        other => other.into(),
    }
}

fn write_csv(out: &mut impl Write, query: UserQuery) -> anyhow::Result<()> {
    writeln!(
        out,
        "{}",
        query
            .columns()
            .iter()
            .map(|n| csv_field(n))
            .collect::<Vec<_>>()
            .join(",")
    )?;
    query
        .for_each(|cells| {
            let fields: Vec<String> = cells.iter().map(|c| csv_field(&text(c))).collect();
            writeln!(out, "{}", fields.join(","))
        })
        .map_err(explain)
}

/// An array of objects, written by hand so that the keys keep the SELECT's order.
fn write_json(out: &mut impl Write, query: UserQuery) -> anyhow::Result<()> {
    writeln!(out, "[")?;
    let names = query.columns().to_vec();
    let mut first = true;
    query
        .for_each(|cells| {
            let fields: Vec<String> = names
                .iter()
                .zip(cells)
                .map(|(n, c)| format!("    {}: {}", serde_json::Value::from(n.as_str()), json(c)))
                .collect();
            write!(
                out,
                "{}  {{\n{}\n  }}",
                if first { "" } else { ",\n" },
                fields.join(",\n")
            )?;
            first = false;
            Ok(())
        })
        .map_err(explain)?;
    writeln!(out, "{}]", if first { "" } else { "\n" })?;
    Ok(())
}

/// Columns padded to their widest cell, a rule under the names, the row count.
fn write_table(out: &mut impl Write, query: UserQuery) -> anyhow::Result<()> {
    let names = query.columns().to_vec();
    let names = &names[..];
    let mut table: Vec<Vec<String>> = Vec::new();
    query
        .for_each(|cells| {
            table.push(cells.iter().map(text).collect());
            Ok(())
        })
        .map_err(explain)?;
    let widths: Vec<usize> = (0..names.len())
        .map(|k| {
            table
                .iter()
                .map(|row| row[k].chars().count())
                .chain([names[k].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[String]| {
        cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect::<Vec<_>>()
            .join("  ")
            .trim_end()
            .to_string()
    };
    writeln!(out, "{}", line(names))?;
    writeln!(
        out,
        "{}",
        widths
            .iter()
            .map(|w| "-".repeat(*w))
            .collect::<Vec<_>>()
            .join("  ")
    )?;
    for row in &table {
        writeln!(out, "{}", line(row))?;
    }
    writeln!(
        out,
        "({} row{})",
        table.len(),
        if table.len() == 1 { "" } else { "s" }
    )?;
    Ok(())
}
