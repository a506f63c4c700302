//! Where the database is and how to reach it, chosen like psql does.
//!
//! Order: an explicit `--db` URL or connection string, else `DATABASE_URL`, else the
//! libpq variables (`PGHOST`, `PGPORT`, `PGUSER`, `PGPASSWORD`, `PGDATABASE`,
//! `PGSSLMODE`, `PGAPPNAME`), with libpq's defaults for whatever is unset. The password
//! never leaves this module in a message: [`DbTarget`]'s `Display` omits it.

use std::fmt;
use std::str::FromStr;

use std::path::PathBuf;

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio_postgres::config::{Host, SslMode};
use tokio_postgres::{Client, Config, Connection, NoTls, Socket};

use super::tls::Verify;

/// The stream of a connection, plain or TLS.
pub type DbConnection = Connection<Socket, AnyTlsStream>;
use super::DbError;

/// A parsed connection target that prints without its password.
#[derive(Clone)]
pub struct DbTarget {
    config: Config,
    verify: Verify,
    root_cert: Option<PathBuf>,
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

    /// Parses a `postgres://` URL or a `key=value` connection string. `sslmode` takes
    /// libpq's values (disable, prefer, require, verify-ca, verify-full) and
    /// `sslrootcert` a PEM file (see [`super::tls`]).
    pub fn parse(s: &str) -> Result<DbTarget, DbError> {
        let (rest, sslmode, root_cert) = take_tls_params(s);
        let mut config = Config::from_str(&rest).map_err(|e| DbError::BadTarget(e.to_string()))?;
        let verify = apply_sslmode(&mut config, sslmode.as_deref())?;
        let mut target = DbTarget {
            config,
            verify,
            root_cert: root_cert.map(PathBuf::from),
        };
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
        // An unknown PGSSLMODE falls back to libpq's default, prefer.
        let verify = apply_sslmode(&mut config, var("PGSSLMODE").as_deref()).unwrap_or_default();
        let mut target = DbTarget {
            config,
            verify,
            root_cert: var("PGSSLROOTCERT").map(PathBuf::from),
        };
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
        DbTarget {
            config,
            verify: self.verify,
            root_cert: self.root_cert.clone(),
        }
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
        let (client, connection) = self.connect_raw().await?;
        tokio::spawn(async move {
            if let Err(e) = connection.await {
                tracing::debug!(error = %e, "database connection closed");
            }
        });
        Ok(client)
    }

    /// Opens a connection and hands back its driver, for callers that must poll it
    /// themselves (LISTEN: notifications arrive only through `poll_message`).
    pub async fn connect_raw(&self) -> Result<(Client, DbConnection), DbError> {
        let err = |e| DbError::Connect {
            target: self.to_string(),
            cause: e,
        };
        if self.config.get_ssl_mode() == SslMode::Disable {
            return self.config.connect(BoxedTls(NoTls)).await.map_err(err);
        }
        let tls = super::tls::connector(self.verify, self.root_cert.as_deref())
            .map_err(|e| DbError::BadTarget(e.to_string()))?;
        self.config.connect(BoxedTls(tls)).await.map_err(err)
    }
}

/// Replaces the database name in a `postgres://` URL, keeping everything else.
pub fn url_with_dbname(url: &str, dbname: &str) -> String {
    let (base, query) = url
        .split_once('?')
        .map_or((url, None), |(b, q)| (b, Some(q)));
    let scheme_end = base.find("://").map_or(0, |i| i + 3);
    let authority_end = base[scheme_end..]
        .find('/')
        .map_or(base.len(), |i| scheme_end + i);
    let mut out = format!("{}/{}", &base[..authority_end], dbname);
    if let Some(q) = query {
        out.push('?');
        out.push_str(q);
    }
    out
}

/// Takes `sslmode` and `sslrootcert` out of a URL's query or a key=value string.
fn take_tls_params(s: &str) -> (String, Option<String>, Option<String>) {
    let (mut mode, mut root) = (None, None);
    let mut take = |k: &str, v: &str| match k {
        "sslmode" => {
            mode = Some(v.to_string());
            true
        }
        "sslrootcert" => {
            root = Some(v.to_string());
            true
        }
        _ => false,
    };
    let rest = if s.starts_with("postgres://") || s.starts_with("postgresql://") {
        match s.split_once('?') {
            Some((base, query)) => {
                let kept: Vec<&str> = query
                    .split('&')
                    .filter(|kv| match kv.split_once('=') {
                        Some((k, v)) => !take(k, v),
                        None => true,
                    })
                    .collect();
                if kept.is_empty() {
                    base.to_string()
                } else {
                    format!("{base}?{}", kept.join("&"))
                }
            }
            None => s.to_string(),
        }
    } else {
        s.split_whitespace()
            .filter(|kv| match kv.split_once('=') {
                Some((k, v)) => !take(k.trim(), v.trim_matches('\'')),
                None => true,
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    (rest, mode, root)
}

fn apply_sslmode(config: &mut Config, mode: Option<&str>) -> Result<Verify, DbError> {
    let (ssl, verify) = match mode {
        None | Some("prefer") | Some("allow") => (SslMode::Prefer, Verify::None),
        Some("disable") => (SslMode::Disable, Verify::None),
        Some("require") => (SslMode::Require, Verify::None),
        Some("verify-ca") => (SslMode::Require, Verify::Ca),
        Some("verify-full") => (SslMode::Require, Verify::Full),
        Some(other) => {
            return Err(DbError::BadTarget(format!(
                "sslmode '{other}': expected disable, prefer, require, verify-ca or verify-full"
            )))
        }
    };
    config.ssl_mode(ssl);
    Ok(verify)
}

/// Erases the TLS stream type so plain and TLS connections share one type.
struct BoxedTls<T>(T);

impl<T> tokio_postgres::tls::MakeTlsConnect<Socket> for BoxedTls<T>
where
    T: tokio_postgres::tls::MakeTlsConnect<Socket>,
    T::Stream: Send + Unpin + 'static,
    T::TlsConnect: Send,
    <T::TlsConnect as tokio_postgres::tls::TlsConnect<Socket>>::Future: Send + 'static,
{
    type Stream = AnyTlsStream;
    type TlsConnect = BoxedConnect<T::TlsConnect>;
    type Error = T::Error;

    fn make_tls_connect(&mut self, domain: &str) -> Result<Self::TlsConnect, Self::Error> {
        self.0.make_tls_connect(domain).map(BoxedConnect)
    }
}

/// See [`BoxedTls`].
struct BoxedConnect<C>(C);

impl<C> tokio_postgres::tls::TlsConnect<Socket> for BoxedConnect<C>
where
    C: tokio_postgres::tls::TlsConnect<Socket> + Send,
    C::Stream: Send + Unpin + 'static,
    C::Future: Send + 'static,
{
    type Stream = AnyTlsStream;
    type Error = C::Error;
    type Future =
        std::pin::Pin<Box<dyn std::future::Future<Output = Result<Self::Stream, C::Error>> + Send>>;

    fn connect(self, stream: Socket) -> Self::Future {
        let fut = self.0.connect(stream);
        Box::pin(async move {
            let s = fut.await?;
            Ok(AnyTlsStream(Box::new(s)))
        })
    }
}

/// A plain or TLS stream behind one type.
pub struct AnyTlsStream(Box<dyn tokio_postgres::tls::TlsStream + Send + Unpin>);

impl AsyncRead for AnyTlsStream {
    fn poll_read(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut *self.0).poll_read(cx, buf)
    }
}

impl AsyncWrite for AnyTlsStream {
    fn poll_write(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
        buf: &[u8],
    ) -> std::task::Poll<std::io::Result<usize>> {
        std::pin::Pin::new(&mut *self.0).poll_write(cx, buf)
    }
    fn poll_flush(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut *self.0).poll_flush(cx)
    }
    fn poll_shutdown(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut *self.0).poll_shutdown(cx)
    }
}

impl tokio_postgres::tls::TlsStream for AnyTlsStream {
    fn channel_binding(&self) -> tokio_postgres::tls::ChannelBinding {
        self.0.channel_binding()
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

/// Drives `connection` in a task of its own and passes on a `()` for each of its
/// notifications, until it closes (the receiver then ends) or the task is aborted.
///
/// tokio-postgres hands notifications only to whoever polls the connection with
/// `Connection::poll_message`; the usual `connection.await` drops them.
pub fn forward_notifications<S, T>(
    mut connection: Connection<S, T>,
) -> (
    tokio::task::JoinHandle<()>,
    tokio::sync::mpsc::UnboundedReceiver<()>,
)
where
    S: AsyncRead + AsyncWrite + Unpin + Send + 'static,
    T: AsyncRead + AsyncWrite + Unpin + Send + 'static,
{
    use futures_util::StreamExt;
    let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
    let driver = tokio::spawn(async move {
        let mut messages = futures_util::stream::poll_fn(move |cx| connection.poll_message(cx));
        while let Some(m) = messages.next().await {
            match m {
                Ok(tokio_postgres::AsyncMessage::Notification(_)) => {
                    if tx.send(()).is_err() {
                        return;
                    }
                }
                Ok(_) => {}
                Err(e) => {
                    tracing::debug!(error = %e, "notification connection closed");
                    return;
                }
            }
        }
    });
    (driver, rx)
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
    fn the_dbname_of_a_url_is_replaced_and_the_rest_kept() {
        assert_eq!(
            url_with_dbname("postgres://a:b@h:1/old?sslmode=require", "new"),
            "postgres://a:b@h:1/new?sslmode=require"
        );
        assert_eq!(
            url_with_dbname("postgres://a@h", "new"),
            "postgres://a@h/new"
        );
    }

    #[test]
    fn libpq_sslmodes_are_understood() {
        let t = DbTarget::parse(
            "postgres://a@h/db?sslmode=verify-full&sslrootcert=/tmp/ca.pem&connect_timeout=5",
        )
        .unwrap();
        assert_eq!(t.verify, Verify::Full);
        assert_eq!(
            t.root_cert.as_deref(),
            Some(std::path::Path::new("/tmp/ca.pem"))
        );
        assert_eq!(t.config().get_ssl_mode(), SslMode::Require);
        let t = DbTarget::parse("host=h user=a sslmode=verify-ca dbname=x").unwrap();
        assert_eq!((t.verify, t.dbname()), (Verify::Ca, "x"));
        assert!(DbTarget::parse("postgres://a@h/db?sslmode=bogus").is_err());
    }

    #[test]
    fn a_bad_url_is_an_error_not_a_panic() {
        assert!(DbTarget::parse("postgres://host:notaport/db").is_err());
    }
}
