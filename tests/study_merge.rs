//! `rubsim study` sharded as a Slurm array and merged: the shards' merge is the unsharded table
//! byte for byte, and a merge refuses a shard of another study, one twice or missing, an edited
//! shard, a shard as its own output, and `--best` of a shard.

#[path = "study_support.rs"]
#[allow(dead_code)]
mod study_support;
#[path = "support.rs"]
#[allow(dead_code)]
mod support;

use std::path::PathBuf;

use study_support::{ok, study, write_study};
use support::{stderr, temp_dir};

#[test]
fn slurm_array_shards_merge_into_the_unsharded_table() {
    let dir = temp_dir("study", "shards");
    let spec = write_study(&dir, "");
    let whole = dir.join("whole");
    ok(&study(&[spec.to_str().unwrap(), "--out", whole.to_str().unwrap(), "--quiet"], &[]));
    // A job array `--array=1-2`: task ids 1 and 2, minimum 1.
    let mut shards = Vec::new();
    for id in ["1", "2"] {
        let shard = dir.join(format!("shard-{id}"));
        let env = [("SLURM_ARRAY_TASK_ID", id), ("SLURM_ARRAY_TASK_COUNT", "2"), ("SLURM_ARRAY_TASK_MIN", "1")];
        ok(&study(&[spec.to_str().unwrap(), "--out", shard.to_str().unwrap(), "--quiet"], &env));
        let csv = std::fs::read_to_string(shard.join("study.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 3, "each shard runs half the points: {csv}");
        shards.push(shard);
    }
    let merged = dir.join("merged");
    let mut args: Vec<&str> = vec!["merge"];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    args.extend(["--out", merged.to_str().unwrap()]);
    ok(&study(&args, &[]));
    assert_eq!(std::fs::read(merged.join("study.csv")).unwrap(), std::fs::read(whole.join("study.csv")).unwrap());
    // --best of a shard blamed an absent --pareto (its default front had no numbers there):
    // a shard is no study to rank, so it is refused naming the merge.
    let o = study(&[shards[0].to_str().unwrap(), "--best"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is shard 0/2 of study two-by-two, 3 of its 6 points; merge the shards first"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("--pareto"), "{}", stderr(&o));
    ok(&study(&[merged.to_str().unwrap(), "--best"], &[]));
    // One shard alone, or a shard of another study, is refused.
    let o = study(&["merge", shards[0].to_str().unwrap(), "--out", dir.join("half").to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("shard 1/2 is missing"), "{}", stderr(&o));
    let other_dir = dir.join("other");
    std::fs::create_dir_all(&other_dir).unwrap();
    let other = write_study(&other_dir, "# another study\n");
    let foreign = dir.join("foreign");
    let env = [("JOB_COMPLETION_INDEX", "1")];
    ok(&study(&[other.to_str().unwrap(), "--out", foreign.to_str().unwrap(), "--shards", "2", "--quiet"], &env));
    let o = study(
        &[
            "merge",
            shards[0].to_str().unwrap(),
            foreign.to_str().unwrap(),
            "--out",
            dir.join("mixed").to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is of another study"), "{}", stderr(&o));
    // A study.json is input: a shard index beyond its count, or a study text whose heat map
    // names no varied key, is refused naming it (both panicked before).
    let tampered = |name: &str, edit: &dyn Fn(&mut serde_json::Value)| {
        // The first shard's study.json, edited; the merge takes the study's text from it.
        let copy = dir.join(name);
        std::fs::create_dir_all(&copy).unwrap();
        let mut results: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(shards[0].join("study.json")).unwrap()).unwrap();
        edit(&mut results);
        std::fs::write(copy.join("study.json"), results.to_string()).unwrap();
        let merged = dir.join(format!("{name}-merged"));
        study(&["merge", copy.to_str().unwrap(), shards[1].to_str().unwrap(), "--out", merged.to_str().unwrap()], &[])
    };
    let o = tampered("index", &|r| r["shard"]["index"] = 5.into());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("shard 5/2: the index must be below the count"), "{}", stderr(&o));
    // Issue 31, item 10: the merge's output is never one of its shards (with --force it deleted
    // that shard's runs).
    let o = study(
        &[
            "merge",
            shards[0].to_str().unwrap(),
            shards[1].to_str().unwrap(),
            "--out",
            shards[0].to_str().unwrap(),
            "--force",
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is an input of this command"), "{}", stderr(&o));
    assert!(shards[0].join("points").is_dir(), "the shard's runs were deleted");
    // Issue 31, item 6: a shard without its records, with an edited study text, or with a
    // record outside its points/ was merged (exit 0, "12 of 24 points"; the edit unseen; `/etc`
    // kept).
    let o = tampered("empty", &|r| r["records"] = serde_json::json!([]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("has recorded 0 of its 3 points; run it to the end first"), "{}", stderr(&o));
    let o = tampered("edited", &|r| r["spec_text"] = format!("# edited\n{}", r["spec_text"].as_str().unwrap()).into());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("edited/study.json: its study text was edited after the run"), "{}", stderr(&o));
    // Without the CRC (an earlier rubsim's study.json), the texts of the shards are compared.
    let o = tampered("edited-old", &|r| {
        r["spec_text"] = format!("# edited\n{}", r["spec_text"].as_str().unwrap()).into();
        r.as_object_mut().unwrap().remove("text_crc");
    });
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds another study text"), "{}", stderr(&o));
    // The same edit made to every shard's text was merged: the CRC kept beside the text tells.
    let both: Vec<PathBuf> = shards
        .iter()
        .map(|shard| {
            let copy = dir.join(format!("both-{}", shard.file_name().unwrap().to_string_lossy()));
            std::fs::create_dir_all(&copy).unwrap();
            let mut r: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(shard.join("study.json")).unwrap()).unwrap();
            r["spec_text"] = r["spec_text"].as_str().unwrap().replace("\"two-by-two\"", "\"edited\"").into();
            std::fs::write(copy.join("study.json"), r.to_string()).unwrap();
            copy
        })
        .collect();
    let both_merged = dir.join("both-merged");
    let args = ["merge", both[0].to_str().unwrap(), both[1].to_str().unwrap(), "--out", both_merged.to_str().unwrap()];
    let o = study(&args, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("its study text was edited after the run"), "{}", stderr(&o));
    let o = tampered("outside", &|r| r["records"][0]["dir"] = "/etc".into());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("in `/etc` is not shard 0/2's"), "{}", stderr(&o));
    let heatmap = "\n[[figures.heatmap]]\nx = \"nowhere\"\ny = \"unbalance.force\"\nmetric = \"passed\"\n";
    // (Without the text's CRC, as an earlier rubsim wrote study.json, so the text itself is judged.)
    let o = tampered("spec", &|r| {
        r["spec_text"] = format!("{}{heatmap}", r["spec_text"].as_str().unwrap()).into();
        r.as_object_mut().unwrap().remove("text_crc");
    });
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("figures.heatmap[1].x"), "{}", stderr(&o));
}
