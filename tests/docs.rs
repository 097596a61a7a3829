//! The documentation cannot go stale silently: every repository path a page cites in code (a
//! source file, a scenario, a study, a page) exists, every relative link resolves, and every
//! `rubsim` command a page shows is a command of the binary with the flags it shows.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// The top-level folders of the repository: a cited path that starts with one is a path of it.
const TOPS: [&str; 11] = [
    "plant/",
    "orchestrator/",
    "protocol/",
    "controller/",
    "fmu/",
    "scenarios/",
    "studies/",
    "docs/",
    "python/",
    "tests/",
    ".ci/",
];

/// The pages: the README, CONTRIBUTING, BENCHMARKS, docs/ and python/README.md.
fn pages() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "md") {
                out.push(p);
            }
        }
    }
    let root = Path::new(ROOT);
    let mut out: Vec<PathBuf> =
        ["README.md", "CONTRIBUTING.md", "BENCHMARKS.md", "python/README.md"].iter().map(|f| root.join(f)).collect();
    walk(&root.join("docs"), &mut out);
    out
}

/// The code spans of a page (`…`) and the lines of its shell code blocks (```sh, bash or
/// console; a bare block is output, not commands).
fn code(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut fence: Option<bool> = None;
    for line in text.lines() {
        if let Some(rest) = line.trim_start().strip_prefix("```") {
            fence = match fence {
                Some(_) => None,
                None => Some(["sh", "bash", "console"].contains(&rest.trim())),
            };
            continue;
        }
        match fence {
            Some(true) => out.push(line.to_string()),
            Some(false) => {}
            None => out.extend(line.split('`').skip(1).step_by(2).map(str::to_string)),
        }
    }
    out
}

/// The repository paths a piece of code cites: words that start with a top-level folder and
/// hold no placeholder, without trailing punctuation, an anchor or a line number.
fn cited_paths(code: &str) -> Vec<String> {
    code.split(|c: char| c.is_whitespace() || ",;()'\"=".contains(c))
        .map(|w| w.trim_end_matches(['.', ':']))
        .filter(|w| TOPS.iter().any(|t| w.starts_with(t)))
        .filter(|w| !w.contains(['*', '…', '{', '<', '$', '[']))
        .map(|w| w.split(['#', ':']).next().unwrap_or(w).to_string())
        .collect()
}

/// The .gitignore files of the repository's root and top-level folders: (folder, text).
fn ignore_files(root: &Path) -> Vec<(String, String)> {
    std::iter::once("")
        .chain(TOPS)
        .filter_map(|top| std::fs::read_to_string(root.join(top).join(".gitignore")).ok().map(|t| (top.to_string(), t)))
        .collect()
}

/// Whether a cited path is one a command makes (python/.venv, target/, out/…): a line of a
/// .gitignore matches it, so a fresh clone need not hold it.
fn made_by_a_command(path: &str, ignores: &[(String, String)]) -> bool {
    ignores.iter().any(|(dir, text)| {
        let Some(inside) = path.strip_prefix(dir.as_str()) else { return false };
        let parts: Vec<&str> = inside.split('/').filter(|p| !p.is_empty()).collect();
        text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#') && !l.contains('*')).any(|line| {
            let name = line.trim_matches('/');
            if line.starts_with('/') {
                parts.first() == Some(&name)
            } else {
                parts.contains(&name)
            }
        })
    })
}

/// The relative links of a page's text.
fn links(text: &str) -> Vec<String> {
    text.split("](")
        .skip(1)
        .filter_map(|rest| rest.split(')').next())
        .filter(|l| !l.starts_with("http") && !l.starts_with('#') && !l.contains(' '))
        .map(|l| l.split('#').next().unwrap_or(l).to_string())
        .collect()
}

/// The `rubsim` commands in a piece of code: (subcommand, the words after it up to the next
/// `|`, `&&` or `;`). A command starts the code, or follows `$ `, `&&`, `|` or `;`.
fn commands(code: &str) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    for part in code.split(['|', ';']).flat_map(|p| p.split("&&")) {
        let words: Vec<&str> = part.split_whitespace().skip_while(|w| *w == "$").collect();
        let Some((first, rest)) = words.split_first() else { continue };
        if !(*first == "rubsim" || first.ends_with("/rubsim")) {
            continue;
        }
        let Some((sub, args)) = rest.split_first() else { continue };
        let mut sub = sub.to_string();
        if sub == "study" && args.first() == Some(&"merge") {
            sub = "study merge".into();
        }
        out.push((sub, args.iter().map(|a| a.to_string()).collect()));
    }
    out
}

/// `rubsim SUB --help`, or `None` if SUB is no command.
fn help(sub: &str) -> Option<String> {
    let o = Command::new(env!("CARGO_BIN_EXE_rubsim")).args(sub.split(' ')).arg("--help").output().unwrap();
    o.status.success().then(|| String::from_utf8_lossy(&o.stdout).into_owned())
}

#[test]
fn every_cited_path_link_and_command_exists() {
    let root = Path::new(ROOT);
    let mut stale = Vec::new();
    let mut helps: BTreeMap<String, Option<String>> = BTreeMap::new();
    let mut counted = (0, 0, 0);
    let ignores = ignore_files(root);
    for page in pages() {
        let Ok(text) = std::fs::read_to_string(&page) else { continue };
        let dir = page.parent().unwrap();
        let name = page.strip_prefix(root).unwrap_or(&page).display().to_string();
        for piece in code(&text) {
            for path in cited_paths(&piece) {
                counted.0 += 1;
                if !root.join(&path).exists() && !dir.join(&path).exists() && !made_by_a_command(&path, &ignores) {
                    stale.push(format!("{name}: path {path}"));
                }
            }
            for (sub, args) in commands(&piece) {
                counted.2 += 1;
                let Some(text) = helps.entry(sub.clone()).or_insert_with(|| help(&sub)) else {
                    stale.push(format!("{name}: command `rubsim {sub}`"));
                    continue;
                };
                for flag in args.iter().filter(|a| a.starts_with("--") && a.len() > 2) {
                    let flag = flag.split('=').next().unwrap_or(flag);
                    if !text.contains(flag) {
                        stale.push(format!("{name}: `rubsim {sub}` has no {flag}"));
                    }
                }
            }
        }
        for link in links(&text) {
            counted.1 += 1;
            if !dir.join(&link).exists() {
                stale.push(format!("{name}: link {link}"));
            }
        }
    }
    eprintln!("{} paths, {} links, {} commands checked", counted.0, counted.1, counted.2);
    assert!(counted.0 > 50 && counted.1 > 20 && counted.2 > 20, "too little found: {counted:?}");
    assert!(stale.is_empty(), "stale documentation:\n{}", stale.join("\n"));
}

#[test]
fn the_scanner_finds_what_it_checks() {
    let page = "See `plant/src/lib.rs:12`, `out/DIR/x`, [m](docs/model.md#a).\n```sh\n$ rubsim run s.toml --out d | tail\n```\n```python\nfrom rubsim import x\n```\n```\nerror: `studies/none.toml`\n```\n";
    let pieces = code(page);
    assert_eq!(cited_paths(&pieces.join(" ")), ["plant/src/lib.rs"]);
    assert_eq!(links(page), ["docs/model.md"]);
    let ignored =
        [("".to_string(), "/target\n".to_string()), ("python/".to_string(), ".venv/\n*.egg-info/\n".to_string())];
    assert!(made_by_a_command("python/.venv/bin/pip", &ignored));
    assert!(made_by_a_command("target/release/rubsim", &ignored));
    assert!(!made_by_a_command("plant/target/x", &ignored));
    assert!(!made_by_a_command("python/venv/bin/pip", &ignored));
    assert!(!made_by_a_command("docs/.venv/bin/pip", &ignored));
    let found: Vec<_> = pieces.iter().flat_map(|p| commands(p)).collect();
    assert_eq!(found, [("run".to_string(), vec!["s.toml".to_string(), "--out".into(), "d".into()])]);
}

/// The worked example of docs/studies.md is the shipped `studies/f-perm.toml`, word for word.
#[test]
fn the_worked_study_is_the_shipped_one() {
    let page = std::fs::read_to_string(Path::new(ROOT).join("docs/studies.md")).unwrap();
    let from = page.find("`studies/f-perm.toml` (shipped").expect("the worked example");
    let block = &page[from..];
    let start = block.find("```toml\n").expect("its TOML") + "```toml\n".len();
    let end = start + block[start..].find("```").expect("the block's end");
    let shipped = std::fs::read_to_string(Path::new(ROOT).join("studies/f-perm.toml")).unwrap();
    assert_eq!(&block[start..end], shipped, "docs/studies.md's worked example differs from studies/f-perm.toml");
}

/// Every "protocol version N" a page states is the protocol's own version.
#[test]
fn the_protocol_version_stated_is_the_protocols() {
    let mut stated = Vec::new();
    for page in pages() {
        let Ok(text) = std::fs::read_to_string(&page) else { continue };
        let flat = text.split_whitespace().collect::<Vec<_>>().join(" ");
        for (at, _) in flat.match_indices("protocol version") {
            let after = flat[at + "protocol version".len()..].trim_start_matches([' ', '(', '`', '=']);
            let digits: String = after.chars().take_while(char::is_ascii_digit).collect();
            if let Ok(v) = digits.parse::<u64>() {
                stated.push((page.display().to_string(), v));
            }
        }
    }
    assert!(!stated.is_empty(), "no page states the protocol version");
    let wrong: Vec<_> = stated.iter().filter(|(_, v)| *v != u64::from(protocol::PROTOCOL_VERSION)).collect();
    assert!(wrong.is_empty(), "pages state another version than {}: {wrong:?}", protocol::PROTOCOL_VERSION);
}
