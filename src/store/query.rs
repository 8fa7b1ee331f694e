//! `sweep query`: a user's SQL on the read-only connection, its rows handed
//! to the caller one by one as typed cells (so that a large result streams),
//! and SQLite's refusal of a write explained.

use super::Store;

/// One value of a result row, as SQLite typed it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell<'a> {
    Null,
    Integer(i64),
    Real(f64),
    /// UTF-8 as stored (SQLite does not check it).
    Text(&'a [u8]),
    /// A blob, by its length only.
    Blob(usize),
}

/// Why a user's query stopped.
#[derive(Debug, thiserror::Error)]
pub enum QueryError {
    /// The SQL tried to write: the connection is read-only by design.
    #[error(
        "{path}: `sweep query` is read-only by design, so that nothing it runs can change results \
         (SQLite refused the write: {message}); change the database with sqlite3 if you must"
    )]
    ReadOnly { path: String, message: String },
    /// SQLite refused the SQL (syntax, unknown table, …).
    #[error("{path}: {message}")]
    Sql { path: String, message: String },
    /// The caller could not take a row (its output closed, say).
    #[error(transparent)]
    Output(std::io::Error),
}

/// A user's query, prepared: its column names, then its rows.
pub struct UserQuery<'s> {
    statement: rusqlite::Statement<'s>,
    columns: Vec<String>,
    store: &'s Store,
}

impl Store {
    /// Prepare a user's `sql` on this (read-only) connection.
    pub fn user_query(&self, sql: &str) -> Result<UserQuery<'_>, QueryError> {
        let statement = self.conn.prepare(sql).map_err(|e| self.refusal(e))?;
        let columns = statement.column_names().map(|s| s.to_string()).collect();
        Ok(UserQuery {
            statement,
            columns,
            store: self,
        })
    }

    /// SQLite's words, with the database and, for a write, why it is refused.
    fn refusal(&self, e: rusqlite::Error) -> QueryError {
        let path = self.path.display().to_string();
        let message = e.to_string();
        let readonly = matches!(e.sqlite_error_code(), Some(rusqlite::ErrorCode::ReadOnly))
            || message.contains("readonly");
        if readonly {
            QueryError::ReadOnly { path, message }
        } else {
            QueryError::Sql { path, message }
        }
    }
}

impl UserQuery<'_> {
    /// The result's column names, in the SELECT's order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Run the query and give `row` each row in order, as typed cells.
    pub fn for_each(
        mut self,
        mut row: impl FnMut(&[Cell]) -> std::io::Result<()>,
    ) -> Result<(), QueryError> {
        use rusqlite::types::ValueRef;
        let store = self.store;
        let refused = |e: rusqlite::Error| store.refusal(e);
        let width = self.columns.len();
        let mut rows = self.statement.query([]).map_err(refused)?;
        while let Some(r) = rows.next().map_err(refused)? {
            let mut cells = Vec::with_capacity(width);
            for k in 0..width {
                cells.push(match r.get_ref(k).map_err(refused)? {
                    ValueRef::Null => Cell::Null,
                    ValueRef::Integer(i) => Cell::Integer(i),
                    ValueRef::Real(f) => Cell::Real(f),
                    ValueRef::Text(t) => Cell::Text(t),
                    ValueRef::Blob(b) => Cell::Blob(b.len()),
                });
            }
            row(&cells).map_err(QueryError::Output)?;
        }
        Ok(())
    }
}
