//! `sweep query`: SQL on a read-only connection (SQLite refuses any write).

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use rusqlite::types::ValueRef;
use rusqlite::Rows;

use crate::store::Store;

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

fn text(v: ValueRef) -> String {
    match v {
        ValueRef::Null => String::new(),
        ValueRef::Integer(i) => i.to_string(),
        ValueRef::Real(f) => f.to_string(),
        ValueRef::Text(t) => String::from_utf8_lossy(t).into_owned(),
        ValueRef::Blob(b) => format!("<{} bytes>", b.len()),
    }
}

fn json(v: ValueRef) -> serde_json::Value {
    match v {
        ValueRef::Null => serde_json::Value::Null,
        ValueRef::Integer(i) => i.into(),
        ValueRef::Real(f) => {
            serde_json::Number::from_f64(f).map_or(serde_json::Value::Null, Into::into)
        }
        ValueRef::Text(t) => String::from_utf8_lossy(t).into_owned().into(),
        ValueRef::Blob(b) => format!("<{} bytes>", b.len()).into(),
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
    let conn = store.connection();
    let sql_error = |e: rusqlite::Error| explain(&db, e);
    let mut st = conn.prepare(&args.sql).map_err(sql_error)?;
    let names: Vec<String> = st.column_names().map(|s| s.to_string()).collect();
    let mut rows = st.query([]).map_err(sql_error)?;
    let mut out = std::io::stdout().lock();
    match args.format {
        Format::Csv => write_csv(&mut out, &names, &mut rows, &sql_error),
        Format::Json => write_json(&mut out, &names, &mut rows, &sql_error),
        Format::Table => write_table(&mut out, &names, &mut rows, &sql_error),
    }
}

/// SQLite's words, with the database and, for a write, why it is refused.
fn explain(db: &std::path::Path, e: rusqlite::Error) -> anyhow::Error {
    let readonly = matches!(e.sqlite_error_code(), Some(rusqlite::ErrorCode::ReadOnly))
        || e.to_string().contains("readonly");
    if readonly {
        anyhow::anyhow!(
            "{}: `sweep query` is read-only by design, so that nothing it runs can change results \
             (SQLite refused the write: {e}); change the database with sqlite3 if you must",
            db.display()
        )
    } else {
        anyhow::anyhow!("{}: {e}", db.display())
    }
}

/// What turns an SQLite error into the command's.
type Explain<'a> = dyn Fn(rusqlite::Error) -> anyhow::Error + 'a;

fn write_csv(
    out: &mut impl Write,
    names: &[String],
    rows: &mut Rows,
    explain: &Explain,
) -> anyhow::Result<()> {
    writeln!(
        out,
        "{}",
        names
            .iter()
            .map(|n| csv_field(n))
            .collect::<Vec<_>>()
            .join(",")
    )?;
    while let Some(r) = rows.next().map_err(explain)? {
        let fields: Vec<String> = (0..names.len())
            .map(|k| csv_field(&text(r.get_ref_unwrap(k))))
            .collect();
        writeln!(out, "{}", fields.join(","))?;
    }
    Ok(())
}

/// An array of objects, written by hand so that the keys keep the SELECT's order.
fn write_json(
    out: &mut impl Write,
    names: &[String],
    rows: &mut Rows,
    explain: &Explain,
) -> anyhow::Result<()> {
    writeln!(out, "[")?;
    let mut first = true;
    while let Some(r) = rows.next().map_err(explain)? {
        let fields: Vec<String> = names
            .iter()
            .enumerate()
            .map(|(k, n)| {
                format!(
                    "    {}: {}",
                    serde_json::Value::from(n.as_str()),
                    json(r.get_ref_unwrap(k))
                )
            })
            .collect();
        write!(
            out,
            "{}  {{\n{}\n  }}",
            if first { "" } else { ",\n" },
            fields.join(",\n")
        )?;
        first = false;
    }
    writeln!(out, "{}]", if first { "" } else { "\n" })?;
    Ok(())
}

/// Columns padded to their widest cell, a rule under the names, the row count.
fn write_table(
    out: &mut impl Write,
    names: &[String],
    rows: &mut Rows,
    explain: &Explain,
) -> anyhow::Result<()> {
    let mut table: Vec<Vec<String>> = Vec::new();
    while let Some(r) = rows.next().map_err(explain)? {
        table.push(
            (0..names.len())
                .map(|k| text(r.get_ref_unwrap(k)))
                .collect(),
        );
    }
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
