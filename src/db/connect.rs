//! Where the database is and how to reach it, chosen like psql does.
//!
//! Order: an explicit `--db` URL or connection string, else `DATABASE_URL`, else the
//! libpq variables (`PGHOST`, `PGPORT`, `PGUSER`, `PGPASSWORD`, `PGDATABASE`,
//! `PGSSLMODE`, `PGAPPNAME`), with libpq's defaults for whatever is unset. The password
//! never leaves this module in a message: [`DbTarget`]'s `Display` omits it.

use std::fmt;
use std::str::FromStr;

use tokio_postgres::config::{Host, SslMode};
use tokio_postgres::{Client, Config, NoTls};

use super::DbError;

/// A parsed connection target that prints without its password.
#[derive(Clone)]
pub struct DbTarget {
    config: Config,
}

impl DbTarget {
    /// Resolves the target from an explicit string (`--db`), then the environment.
    pub fn resolve(explicit: Option<&str>) -> Result<DbTarget, DbError> {
        if let Some(s) = explicit.filter(|s| !s.is_empty()) {
            return DbTarget::parse(s);
        }
        if let Ok(url) = std::env::var("DATABASE_URL") {
            if !url.is_empty() {
                return DbTarget::parse(&url);
            }
        }
        Ok(DbTarget::from_libpq_env(|k| std::env::var(k).ok()))
    }

    /// Parses a `postgres://` URL or a `key=value` connection string.
    pub fn parse(s: &str) -> Result<DbTarget, DbError> {
        let config = Config::from_str(s).map_err(|e| DbError::BadTarget(e.to_string()))?;
        let mut target = DbTarget { config };
        target.fill_defaults();
        Ok(target)
    }

    /// Builds the target from libpq's `PG*` variables, read through `var`.
    pub fn from_libpq_env(var: impl Fn(&str) -> Option<String>) -> DbTarget {
        let mut config = Config::new();
        if let Some(host) = var("PGHOST") {
            for h in host.split(',') {
                config.host(h);
            }
        }
        if let Some(port) = var("PGPORT").and_then(|p| p.parse::<u16>().ok()) {
            config.port(port);
        }
        if let Some(user) = var("PGUSER") {
            config.user(&user);
        }
        if let Some(pw) = var("PGPASSWORD") {
            config.password(pw);
        }
        if let Some(db) = var("PGDATABASE") {
            config.dbname(&db);
        }
        if let Some(app) = var("PGAPPNAME") {
            config.application_name(&app);
        }
        match var("PGSSLMODE").as_deref() {
            Some("disable") => {
                config.ssl_mode(SslMode::Disable);
            }
            Some("require") | Some("verify-ca") | Some("verify-full") => {
                config.ssl_mode(SslMode::Require);
            }
            _ => {}
        }
        let mut target = DbTarget { config };
        target.fill_defaults();
        target
    }

    /// libpq's defaults: the Unix socket, port 5432, the OS user, dbname = user.
    fn fill_defaults(&mut self) {
        if self.config.get_hosts().is_empty() {
            #[cfg(unix)]
            self.config.host_path("/var/run/postgresql");
            #[cfg(not(unix))]
            self.config.host("localhost");
        }
        if self.config.get_user().is_none() {
            let user = std::env::var("USER").unwrap_or_else(|_| "postgres".to_string());
            self.config.user(&user);
        }
        if self.config.get_dbname().is_none() {
            let user = self.config.get_user().unwrap_or("postgres").to_string();
            self.config.dbname(&user);
        }
        if self.config.get_application_name().is_none() {
            self.config.application_name("tetto");
        }
    }

    /// The same server and credentials, another database.
    pub fn with_dbname(&self, dbname: &str) -> DbTarget {
        let mut config = self.config.clone();
        config.dbname(dbname);
        DbTarget { config }
    }

    /// The database name.
    pub fn dbname(&self) -> &str {
        self.config.get_dbname().unwrap_or("")
    }

    /// The underlying tokio-postgres configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Opens a connection and drives it on the runtime; the connection ends when the
    /// client is dropped.
    pub async fn connect(&self) -> Result<Client, DbError> {
        let (client, connection) =
            self.config
                .connect(NoTls)
                .await
                .map_err(|e| DbError::Connect {
                    target: self.to_string(),
                    source: e,
                })?;
        tokio::spawn(async move {
            if let Err(e) = connection.await {
                tracing::debug!(error = %e, "database connection closed");
            }
        });
        Ok(client)
    }
}

impl fmt::Display for DbTarget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let hosts: Vec<String> = self
            .config
            .get_hosts()
            .iter()
            .map(|h| match h {
                Host::Tcp(s) => s.clone(),
                #[cfg(unix)]
                Host::Unix(p) => p.display().to_string(),
            })
            .collect();
        let port = self.config.get_ports().first().copied().unwrap_or(5432);
        write!(
            f,
            "{}@{}:{}/{}",
            self.config.get_user().unwrap_or(""),
            hosts.join(","),
            port,
            self.dbname()
        )
    }
}

impl fmt::Debug for DbTarget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "DbTarget({self})")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_never_shows_the_password() {
        let t = DbTarget::parse("postgres://alice:s3cret@db.example:6543/city").unwrap();
        let shown = format!("{t} {t:?}");
        assert!(!shown.contains("s3cret"), "{shown}");
        assert_eq!(t.to_string(), "alice@db.example:6543/city");
    }

    #[test]
    fn libpq_variables_fill_the_config() {
        let env = |k: &str| match k {
            "PGHOST" => Some("10.1.2.3".to_string()),
            "PGPORT" => Some("5433".to_string()),
            "PGUSER" => Some("bob".to_string()),
            "PGPASSWORD" => Some("pw".to_string()),
            "PGDATABASE" => Some("gis".to_string()),
            _ => None,
        };
        let t = DbTarget::from_libpq_env(env);
        assert_eq!(t.to_string(), "bob@10.1.2.3:5433/gis");
        assert_eq!(t.config().get_password(), Some(&b"pw"[..]));
    }

    #[test]
    fn a_bad_url_is_an_error_not_a_panic() {
        assert!(DbTarget::parse("postgres://host:notaport/db").is_err());
    }
}
