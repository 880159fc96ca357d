//! Every shipped configuration file loads, and a broken copy of each is refused with the
//! file, line and key named.

use std::path::Path;

use teleop_master::config::MasterConfig;
use teleop_shared::msg::Site;
use teleop_sim::link_process::LinkConfig;
use teleop_sim::scenario::Scenario;
use teleop_slave::config::SlaveConfig;
use teleop_tests::{scratch, workspace_root};

/// Loads a shipped file with the loader of its kind; every file in config/ must have one.
fn load(path: &Path) -> Result<(), String> {
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    let r = if name.starts_with("master") {
        MasterConfig::load(path).map(|_| ())
    } else if name.starts_with("slave") {
        SlaveConfig::load(path).map(|_| ())
    } else if name.starts_with("session") {
        Scenario::load(path).map(|_| ())
    } else if name.starts_with("link") {
        LinkConfig::load(path).map(|_| ())
    } else {
        return Err(format!(
            "{name}: no loader knows this file; add it to this test"
        ));
    };
    r.map_err(|e| e.to_string())
}

fn shipped() -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(workspace_root().join("config"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_shipped_config_file_loads() {
    let files = shipped();
    assert!(files.len() >= 3, "{files:?}");
    for f in &files {
        load(f).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn an_unknown_key_in_any_shipped_file_is_refused_with_its_line() {
    let dir = scratch("configs");
    for f in shipped() {
        let text = std::fs::read_to_string(&f).unwrap();
        // Append an unknown key to the first table of the file.
        let first_table = text.lines().position(|l| l.starts_with('[')).unwrap();
        let mut lines: Vec<&str> = text.lines().collect();
        lines.insert(first_table + 1, "no_such_key = 1");
        let broken = dir.join(f.file_name().unwrap());
        std::fs::write(&broken, lines.join("\n")).unwrap();
        let err = load(&broken).unwrap_err();
        let at = format!("{}:{}:", broken.display(), first_table + 2);
        assert!(err.starts_with(&at), "expected {at} in: {err}");
        assert!(err.contains("no_such_key"), "{err}");
    }
}

#[test]
fn the_shipped_session_scenario_is_the_built_in_default() {
    let path = workspace_root().join("config/session.toml");
    let s = Scenario::load(&path).unwrap();
    assert_eq!(s.file, path, "relative file names resolve against it");
    assert_eq!(
        Scenario {
            file: Default::default(),
            ..s
        },
        Scenario::default()
    );
}

#[test]
fn shipped_master_and_slave_agree_on_every_key() {
    let (m, _) = MasterConfig::load(&workspace_root().join("config/master.toml")).unwrap();
    let (s, _) = SlaveConfig::load(&workspace_root().join("config/slave.toml")).unwrap();
    assert_eq!(m.keys, s.keys);
    assert!(!s.zenoh.listen.is_empty() && !m.zenoh.connect.is_empty());
}

/// The `*-via-link.toml` files are `master.toml` and `slave.toml` with the keys
/// `link.toml` gives each site (and the link's endpoint), nothing else.
#[test]
fn the_via_link_files_match_the_shipped_link_and_differ_from_the_sites_only_in_keys() {
    let root = workspace_root().join("config");
    let link = LinkConfig::load(&root.join("link.toml")).unwrap();
    let (m, _) = MasterConfig::load(&root.join("master-via-link.toml")).unwrap();
    let (s, _) = SlaveConfig::load(&root.join("slave-via-link.toml")).unwrap();
    assert_eq!(m.keys, link.keys.site_plan(Site::Master));
    assert_eq!(s.keys, link.keys.site_plan(Site::Slave));
    for site in [&m.zenoh, &s.zenoh] {
        assert_eq!(
            site.connect, link.zenoh.listen,
            "both sites connect to the link"
        );
        assert!(site.listen.is_empty());
    }
    let (m0, _) = MasterConfig::load(&root.join("master.toml")).unwrap();
    let (s0, _) = SlaveConfig::load(&root.join("slave.toml")).unwrap();
    let (mz, mk) = (m.zenoh.clone(), m.keys.clone());
    assert_eq!(
        m,
        MasterConfig {
            zenoh: mz,
            keys: mk,
            ..m0
        }
    );
    let (sz, sk) = (s.zenoh.clone(), s.keys.clone());
    assert_eq!(
        s,
        SlaveConfig {
            zenoh: sz,
            keys: sk,
            ..s0
        }
    );
}
