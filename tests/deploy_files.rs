//! The deployment files cannot run here (no Docker engine, no cluster): this keeps them
//! parseable and in step with the CLI they call.

use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn yaml_docs(rel: &str) -> Vec<serde_yaml::Value> {
    let text = std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"));
    serde_yaml::Deserializer::from_str(&text)
        .map(|d| serde::Deserialize::deserialize(d).unwrap_or_else(|e| panic!("{rel}: {e}")))
        .collect()
}

/// Every `--flag` in `args` is one `tetto <sub> --help` lists.
fn assert_flags_exist(args: &[String]) {
    let sub = &args[0];
    let help = Command::new(env!("CARGO_BIN_EXE_tetto"))
        .args([sub.as_str(), "--help"])
        .output()
        .unwrap();
    assert!(help.status.success());
    let help = String::from_utf8_lossy(&help.stdout);
    for flag in args.iter().filter(|a| a.starts_with("--")) {
        assert!(
            help.contains(flag.as_str()),
            "`tetto {sub}` has no {flag}:\n{help}"
        );
    }
}

fn strings(v: &serde_yaml::Value) -> Vec<String> {
    v.as_sequence()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn docker_compose_runs_migrate_then_scalable_workers() {
    let docs = yaml_docs("docker-compose.yml");
    let services = &docs[0]["services"];
    for s in ["db", "migrate", "worker"] {
        assert!(services.get(s).is_some(), "service {s} missing");
    }
    let worker = &services["worker"];
    assert!(
        worker.get("container_name").is_none(),
        "a fixed name would stop --scale"
    );
    assert!(
        worker.get("ports").is_none(),
        "published ports would stop --scale"
    );
    let cmd = strings(&worker["command"]);
    assert_eq!(cmd[0], "work");
    assert_flags_exist(&cmd);
    let migrate = strings(&services["migrate"]["command"]);
    assert_eq!(migrate[..2], ["db".to_string(), "migrate".to_string()]);
    assert!(worker["environment"]["DATABASE_URL"]
        .as_str()
        .unwrap()
        .contains("@db:5432/"));
}

#[test]
fn dockerfile_is_multi_stage_and_runs_the_worker_unprivileged_without_test_hooks() {
    let text = std::fs::read_to_string(root().join("Dockerfile")).unwrap();
    assert_eq!(
        text.lines().filter(|l| l.starts_with("FROM ")).count(),
        2,
        "build and runtime stages"
    );
    assert!(text.contains("COPY --from=build"));
    assert!(
        text.contains("cmake") && text.contains("libclang-dev"),
        "HiGHS needs them to build"
    );
    assert!(text
        .lines()
        .any(|l| l.starts_with("USER ") && !l.contains("root")));
    assert!(text.contains(r#"CMD ["work"]"#));
    // The worker's fault injection (feature test-hooks) is for `make test` only.
    let build = text
        .lines()
        .find(|l| l.contains("cargo build"))
        .expect("a cargo build step");
    assert!(
        build.contains("--release") && !build.contains("--features"),
        "{build}"
    );
    assert!(!text.contains("--all-features"));
}

#[test]
fn kubernetes_worker_keda_and_secret_agree() {
    let deployment = &yaml_docs("deploy/k8s/deployment.yaml")[0];
    let secret = &yaml_docs("deploy/k8s/secret.yaml")[0];
    let keda = yaml_docs("deploy/k8s/keda-scaledobject.yaml");
    assert_eq!(deployment["kind"], "Deployment");
    let container = &deployment["spec"]["template"]["spec"]["containers"][0];
    let args = strings(&container["args"]);
    assert_eq!(args[0], "work");
    assert_flags_exist(&args);
    let secret_name = secret["metadata"]["name"].as_str().unwrap();
    assert_eq!(
        container["envFrom"][0]["secretRef"]["name"].as_str(),
        Some(secret_name)
    );
    assert!(secret["stringData"]["DATABASE_URL"]
        .as_str()
        .unwrap()
        .starts_with("postgres://"));
    let scaled = keda
        .iter()
        .find(|d| d["kind"] == "ScaledObject")
        .expect("ScaledObject");
    assert_eq!(
        scaled["spec"]["scaleTargetRef"]["name"],
        deployment["metadata"]["name"]
    );
    let query = scaled["spec"]["triggers"][0]["metadata"]["query"]
        .as_str()
        .unwrap();
    // The kept counts (schema V10), not a count over every job each poll; that the
    // query runs and gives the claimable jobs is checked against PostGIS in
    // tests/queue_scale.rs.
    assert!(query.contains("tetto.queue_status"), "{query}");
    let auth = keda
        .iter()
        .find(|d| d["kind"] == "TriggerAuthentication")
        .expect("TriggerAuthentication");
    assert_eq!(
        auth["spec"]["secretTargetRef"][0]["name"].as_str(),
        Some(secret_name)
    );
    let kustomization = &yaml_docs("deploy/k8s/kustomization.yaml")[0];
    for r in strings(&kustomization["resources"]) {
        assert!(root().join("deploy/k8s").join(&r).exists(), "{r}");
    }
}
