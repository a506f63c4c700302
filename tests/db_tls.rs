//! TLS to PostgreSQL with libpq's sslmode meanings, against a private cluster serving a
//! certificate signed by a test CA (made here with openssl).

use std::path::Path;
use std::process::Command;

use tetto::db::DbTarget;

fn sh(dir: &Path, script: &str) {
    let out = Command::new("bash")
        .arg("-ec")
        .arg(script)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{script}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// The test's own cluster, stopped at the end.
struct TlsCluster {
    dir: tempfile::TempDir,
    bin: String,
    port: u16,
}

impl TlsCluster {
    fn start() -> TlsCluster {
        let dir = tempfile::tempdir().unwrap();
        let major = std::fs::read_dir("/usr/lib/postgresql")
            .expect("PostgreSQL server binaries (scripts/pg.sh installs them)")
            .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
            .max()
            .unwrap();
        let bin = format!("/usr/lib/postgresql/{major}/bin");
        sh(
            dir.path(),
            r#"
            openssl req -x509 -newkey rsa:2048 -nodes -keyout ca.key -out ca.crt -subj /CN=tetto-test-ca -days 2 2>/dev/null
            openssl req -x509 -newkey rsa:2048 -nodes -keyout other.key -out other.crt -subj /CN=other-ca -days 2 2>/dev/null
            openssl req -newkey rsa:2048 -nodes -keyout server.key -out server.csr -subj /CN=localhost 2>/dev/null
            printf 'subjectAltName=DNS:localhost\nbasicConstraints=CA:FALSE\nkeyUsage=digitalSignature,keyEncipherment\nextendedKeyUsage=serverAuth\n' > ext.cnf
            openssl x509 -req -in server.csr -CA ca.crt -CAkey ca.key -CAcreateserial -out server.crt -days 2 -extfile ext.cnf 2>/dev/null
            chmod 600 server.key
            "#,
        );
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let run_as = if is_root() {
            sh(dir.path(), "chmod 755 . && chown -R postgres:postgres .");
            "runuser -u postgres -- "
        } else {
            ""
        };
        let d = dir.path().display();
        sh(
            dir.path(),
            &format!(
                "{run_as}{bin}/initdb -D {d}/data -U postgres --auth=trust >/dev/null
                 {run_as}{bin}/pg_ctl -D {d}/data -l {d}/log -w -o \"-p {port} -k {d} -c listen_addresses=127.0.0.1 -c ssl=on -c ssl_cert_file={d}/server.crt -c ssl_key_file={d}/server.key\" start >/dev/null"
            ),
        );
        TlsCluster { dir, bin, port }
    }

    fn url(&self, host: &str, params: &str) -> String {
        format!("postgres://postgres@{host}:{}/postgres?{params}", self.port)
    }

    fn ca(&self, name: &str) -> String {
        self.dir.path().join(name).display().to_string()
    }
}

impl Drop for TlsCluster {
    fn drop(&mut self) {
        let run_as = if is_root() {
            "runuser -u postgres -- "
        } else {
            ""
        };
        let _ = Command::new("bash")
            .arg("-c")
            .arg(format!(
                "{run_as}{}/pg_ctl -D {}/data -m immediate stop",
                self.bin,
                self.dir.path().display()
            ))
            .output();
    }
}

async fn uses_tls(url: &str) -> Result<bool, String> {
    let client = DbTarget::parse(url)
        .map_err(|e| e.to_string())?
        .connect()
        .await
        .map_err(|e| e.to_string())?;
    let row = client
        .query_one(
            "SELECT ssl FROM pg_stat_ssl WHERE pid = pg_backend_pid()",
            &[],
        )
        .await
        .map_err(|e| e.to_string())?;
    Ok(row.get(0))
}

#[tokio::test]
async fn sslmodes_require_verify_ca_and_verify_full_behave_like_libpq() {
    let c = TlsCluster::start();
    let ca = c.ca("ca.crt");
    let other = c.ca("other.crt");
    assert_eq!(
        uses_tls(&c.url("127.0.0.1", "sslmode=require")).await,
        Ok(true)
    );
    assert_eq!(
        uses_tls(&c.url("127.0.0.1", "sslmode=disable")).await,
        Ok(false)
    );
    // verify-full: the chain and the name must match.
    let full = format!("sslmode=verify-full&sslrootcert={ca}");
    assert_eq!(uses_tls(&c.url("localhost", &full)).await, Ok(true));
    let wrong_name = uses_tls(&c.url("127.0.0.1", &full)).await;
    assert!(
        wrong_name.is_err(),
        "the certificate names localhost, not 127.0.0.1: {wrong_name:?}"
    );
    let wrong_ca = uses_tls(&c.url(
        "localhost",
        &format!("sslmode=verify-full&sslrootcert={other}"),
    ))
    .await;
    assert!(wrong_ca.is_err(), "{wrong_ca:?}");
    // verify-ca: the chain is checked, the name is not.
    let ca_only = format!("sslmode=verify-ca&sslrootcert={ca}");
    assert_eq!(uses_tls(&c.url("127.0.0.1", &ca_only)).await, Ok(true));
    let ca_wrong = uses_tls(&c.url(
        "127.0.0.1",
        &format!("sslmode=verify-ca&sslrootcert={other}"),
    ))
    .await;
    assert!(ca_wrong.is_err(), "{ca_wrong:?}");
}
