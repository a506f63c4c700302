//! A private PostgreSQL cluster for `tetto demo`: created with the machine's own
//! PostgreSQL binaries in a directory of ours, started on a free local port, and left
//! running so the results can be opened in QGIS (the summary says how to stop it).
//!
//! `initdb` and `postgres` refuse to run as root; as root the cluster belongs to the
//! `postgres` system user and the commands run through `runuser`.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Why the private cluster could not be had.
#[derive(Debug, thiserror::Error)]
pub enum ClusterError {
    #[error("no PostgreSQL server binaries under /usr/lib/postgresql; on Debian/Ubuntu: apt-get install postgresql")]
    NoPostgres,
    #[error("PostGIS is not installed for PostgreSQL {major}; on Debian/Ubuntu: apt-get install postgresql-{major}-postgis-3")]
    NoPostgis { major: String },
    #[error("{what} failed in {dir}: {detail}")]
    Command {
        what: &'static str,
        dir: PathBuf,
        detail: String,
    },
    #[error("cluster directory {dir}: {source}")]
    Io {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// A running private cluster.
#[derive(Debug, Clone)]
pub struct PrivateCluster {
    pub data_dir: PathBuf,
    pub bin_dir: PathBuf,
    pub port: u16,
    as_root: bool,
}

impl PrivateCluster {
    /// Starts (creating it first if needed) the cluster in `dir/pgdata`; a cluster
    /// already running there is reused.
    pub fn start(dir: &Path) -> Result<PrivateCluster, ClusterError> {
        let (bin_dir, major) = find_binaries()?;
        if !Path::new(&format!(
            "/usr/share/postgresql/{major}/extension/postgis.control"
        ))
        .exists()
        {
            return Err(ClusterError::NoPostgis { major });
        }
        let io = |source| ClusterError::Io {
            dir: dir.to_path_buf(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        let dir = dir.canonicalize().map_err(io)?;
        let data_dir = dir.join("pgdata");
        let as_root = is_root();
        let mut cluster = PrivateCluster {
            data_dir,
            bin_dir,
            port: 0,
            as_root,
        };
        if !cluster.data_dir.join("PG_VERSION").exists() {
            std::fs::create_dir_all(&cluster.data_dir).map_err(io)?;
            if as_root {
                cluster.run(
                    "chown",
                    Command::new("chown")
                        .args(["-R", "postgres:postgres"])
                        .arg(&dir),
                )?;
            }
            let mut initdb = cluster.pg_command("initdb");
            initdb.arg("-D").arg(&cluster.data_dir).args([
                "-U",
                "postgres",
                "--auth=trust",
                "-E",
                "UTF8",
                "--locale=C.UTF-8",
            ]);
            cluster.run("initdb", &mut initdb)?;
        }
        if let Some(port) = cluster.running_port() {
            cluster.port = port;
            return Ok(cluster);
        }
        cluster.port = free_port().map_err(io)?;
        let opts = format!(
            "-p {} -k {} -c listen_addresses=127.0.0.1 -c fsync=off -c max_connections=100",
            cluster.port,
            dir.display()
        );
        let mut start = cluster.pg_command("pg_ctl");
        start
            .arg("-D")
            .arg(&cluster.data_dir)
            .arg("-l")
            .arg(dir.join("server.log"))
            .args(["-w", "-o", &opts, "start"]);
        cluster.run("pg_ctl start", &mut start)?;
        Ok(cluster)
    }

    /// The superuser URL of a database in this cluster.
    pub fn url(&self, dbname: &str) -> String {
        format!("postgres://postgres@127.0.0.1:{}/{dbname}", self.port)
    }

    /// The command that stops the cluster, for the user.
    pub fn stop_command(&self) -> String {
        let prefix = if self.as_root {
            "runuser -u postgres -- "
        } else {
            ""
        };
        format!(
            "{prefix}{} -D {} stop",
            self.bin_dir.join("pg_ctl").display(),
            self.data_dir.display()
        )
    }

    /// Restarts the server (fast shutdown: sessions are cut, as in a failover), keeping
    /// its port and options; returns once it accepts connections again.
    pub fn restart(&self) -> Result<(), ClusterError> {
        // The server must log to its file: with pg_ctl's stdout it would hold our pipe
        // open and `output()` would never return.
        let log = self.data_dir.parent().map_or_else(
            || self.data_dir.join("server.log"),
            |d| d.join("server.log"),
        );
        let mut cmd = self.pg_command("pg_ctl");
        cmd.arg("-D")
            .arg(&self.data_dir)
            .arg("-l")
            .arg(log)
            .args(["-w", "-m", "fast", "restart"]);
        self.run("pg_ctl restart", &mut cmd)
    }

    /// Stops the server (fast shutdown).
    pub fn stop(&self) -> Result<(), ClusterError> {
        let mut cmd = self.pg_command("pg_ctl");
        cmd.arg("-D")
            .arg(&self.data_dir)
            .args(["-w", "-m", "fast", "stop"]);
        self.run("pg_ctl stop", &mut cmd)
    }

    /// The port of a server already running on this data directory.
    fn running_port(&self) -> Option<u16> {
        let mut status = self.pg_command("pg_ctl");
        status.arg("-D").arg(&self.data_dir).arg("status");
        if !status.output().ok()?.status.success() {
            return None;
        }
        let pid = std::fs::read_to_string(self.data_dir.join("postmaster.pid")).ok()?;
        pid.lines().nth(3)?.trim().parse().ok()
    }

    fn pg_command(&self, tool: &str) -> Command {
        let exe = self.bin_dir.join(tool);
        if self.as_root {
            let mut c = Command::new("runuser");
            c.args(["-u", "postgres", "--"]).arg(exe);
            c
        } else {
            Command::new(exe)
        }
    }

    fn run(&self, what: &'static str, cmd: &mut Command) -> Result<(), ClusterError> {
        let out = cmd.output().map_err(|e| ClusterError::Command {
            what,
            dir: self.data_dir.clone(),
            detail: e.to_string(),
        })?;
        if out.status.success() {
            Ok(())
        } else {
            let err = String::from_utf8_lossy(&out.stderr);
            Err(ClusterError::Command {
                what,
                dir: self.data_dir.clone(),
                detail: err.lines().last().unwrap_or("").trim().to_string(),
            })
        }
    }
}

fn find_binaries() -> Result<(PathBuf, String), ClusterError> {
    let mut majors: Vec<u32> = std::fs::read_dir("/usr/lib/postgresql")
        .map_err(|_| ClusterError::NoPostgres)?
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
        .filter(|m| Path::new(&format!("/usr/lib/postgresql/{m}/bin/initdb")).exists())
        .collect();
    majors.sort_unstable();
    let major = majors.pop().ok_or(ClusterError::NoPostgres)?;
    Ok((
        PathBuf::from(format!("/usr/lib/postgresql/{major}/bin")),
        major.to_string(),
    ))
}

fn free_port() -> std::io::Result<u16> {
    Ok(TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}
