//! `--set KEY=VALUE` on the parsed TOML table, before typing and validation.

use super::ScenarioError;

/// Sets a dotted key (`ring.clearance`, `discs.2.width`: numbers index arrays) to a value
/// written in TOML (`1e-3`, `true`, `"aux"`, `[[0.0, 0.0], [1.0, 500.0]]`); a bare word that is
/// not TOML is taken as a string. Missing tables are created; unknown keys are then rejected by
/// the typed parse like unknown keys in the file.
pub fn apply_override(table: &mut toml::Table, argument: &str) -> Result<(), ScenarioError> {
    let fail = |rule: &str| ScenarioError::Override { argument: argument.into(), rule: rule.into() };
    let (key, raw) = argument.split_once('=').ok_or_else(|| fail("expected KEY=VALUE"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(fail("the key must be a dotted path such as `ring.clearance`"));
    }
    let value = parse_value(raw.trim());
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = table;
    let mut at = 0;
    loop {
        let last = at + 1 == parts.len();
        let part = parts[at];
        if last {
            node.insert(part.to_string(), value);
            return Ok(());
        }
        let entry = node.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        // An array of tables indexed by the next part.
        let next = match entry {
            toml::Value::Table(t) => t,
            toml::Value::Array(items) => {
                let index: usize = parts[at + 1]
                    .parse()
                    .map_err(|_| fail(&format!("`{part}` is a list: index it with a number, e.g. `{part}.0`")))?;
                let len = items.len();
                let item = items
                    .get_mut(index)
                    .ok_or_else(|| fail(&format!("`{part}` has {len} entries; index {index} is out of range")))?;
                at += 1;
                if at + 1 == parts.len() {
                    *item = value;
                    return Ok(());
                }
                item.as_table_mut().ok_or_else(|| fail(&format!("`{part}.{index}` is not a table")))?
            }
            _ => return Err(fail(&format!("`{part}` is a value, not a table"))),
        };
        node = next;
        at += 1;
    }
}

fn parse_value(raw: &str) -> toml::Value {
    format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_nested_and_indexed_keys() {
        let mut t: toml::Table = "[ring]\nclearance = 3e-4\n[[discs]]\nname = \"a\"\nwidth = 0.1\n".parse().unwrap();
        apply_override(&mut t, "ring.clearance=1e-3").unwrap();
        apply_override(&mut t, "discs.0.width = 0.2").unwrap();
        apply_override(&mut t, "solver.projection=false").unwrap();
        apply_override(&mut t, "name=bare words").unwrap();
        assert_eq!(t["ring"]["clearance"].as_float(), Some(1e-3));
        assert_eq!(t["discs"][0]["width"].as_float(), Some(0.2));
        assert_eq!(t["solver"]["projection"].as_bool(), Some(false));
        assert_eq!(t["name"].as_str(), Some("bare words"));
    }

    #[test]
    fn rejects_malformed_arguments() {
        let mut t = toml::Table::new();
        assert!(apply_override(&mut t, "no-equals").is_err());
        assert!(apply_override(&mut t, "a..b=1").is_err());
        let mut t: toml::Table = "[[discs]]\nname = \"a\"\n".parse().unwrap();
        assert!(apply_override(&mut t, "discs.5.width=1").is_err());
        assert!(apply_override(&mut t, "discs.x=1").is_err());
    }
}
