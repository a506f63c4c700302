//! `tetto db grant-worker|grant-reader ROLE`: least-privilege roles.
//!
//! A worker may read the inputs, claim and finish jobs and write results; it cannot
//! alter, drop or write inputs. A reader (a QGIS user) may only select. The role is
//! created (LOGIN, no password) when it does not exist.

use tokio_postgres::Client;

use super::DbError;

const GRANT_WORKER: &str = include_str!("../../sql/grant_worker.sql");
const GRANT_READER: &str = include_str!("../../sql/grant_reader.sql");

/// Which set of grants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grant {
    Worker,
    Reader,
}

/// A role name checked to be a plain identifier, quoted for SQL.
pub fn quote_role(name: &str) -> Result<String, DbError> {
    quote_identifier("role", name)
}

/// A name checked to be a plain identifier, quoted for SQL; `what` names it in the
/// error ("role", "database").
pub fn quote_identifier(what: &str, name: &str) -> Result<String, DbError> {
    let ok = !name.is_empty()
        && name.len() <= 63
        && name
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(format!("\"{name}\""))
    } else {
        Err(DbError::BadTarget(format!(
            "{what} name '{name}': use letters, digits and underscores (at most 63), starting with a letter"
        )))
    }
}

/// Creates the role if needed and grants what `grant` needs, in one transaction.
pub async fn grant(client: &mut Client, role: &str, grant: Grant) -> Result<(), DbError> {
    let quoted = quote_role(role)?;
    let tx = client
        .transaction()
        .await
        .map_err(DbError::query("starting the grants"))?;
    let exists: bool = tx
        .query_one(
            "SELECT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = $1)",
            &[&role],
        )
        .await
        .map_err(DbError::query("looking up the role"))?
        .get(0);
    if !exists {
        tx.batch_execute(&format!("CREATE ROLE {quoted} LOGIN"))
            .await
            .map_err(DbError::query(format!("creating role {role}")))?;
    }
    let sql = match grant {
        Grant::Worker => GRANT_WORKER,
        Grant::Reader => GRANT_READER,
    };
    tx.batch_execute(&sql.replace("{role}", &quoted))
        .await
        .map_err(DbError::query(format!("granting to {role}")))?;
    tx.commit()
        .await
        .map_err(DbError::query("committing the grants"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn role_names_are_checked_before_they_reach_sql() {
        assert_eq!(quote_role("qgis_reader").unwrap(), "\"qgis_reader\"");
        for bad in ["", "x\"; DROP TABLE tetto.job; --", "a b", "1abc", "é"] {
            assert!(quote_role(bad).is_err(), "{bad}");
        }
    }
}
