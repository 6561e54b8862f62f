//! Merging the shard folders of one study into one folder.

use super::*;

/// `gaitlab sweep merge`: copies the case folders of several shard outputs into `out` and
/// writes the tables and plots there. The shards must come from the same sweep file, and
/// every case is checked (its record, `case.toml`, summary and series) before anything is written. The merged folder is
/// built beside `out` and moved into place when complete: a merge that fails leaves no
/// `out` (or the one that was there). `out` must be new, empty, or an earlier merge of the
/// same study.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<String, HarnessError> {
    let first = dirs.first().ok_or_else(|| {
        HarnessError::input("gaitlab sweep merge: name at least one shard folder")
    })?;
    harness::check_folder(out)?;
    let manifest_text = std::fs::read(first.join("sweep.json"))
        .map_err(|e| HarnessError::input(format!("{}: {e}", first.join("sweep.json").display())))?;
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    for d in dirs {
        if abs(d) == abs(out) {
            return Err(HarnessError::input(format!(
                "{}: the merge's output is one of its shards: give -o a new folder",
                out.display()
            )));
        }
        let t = std::fs::read(d.join("sweep.json"))
            .map_err(|e| HarnessError::input(format!("{}: {e}", d.join("sweep.json").display())))?;
        if t != manifest_text {
            return Err(HarnessError::input(format!(
                "{}: sweep.json differs from {}: the shards are not of the same sweep",
                d.display(),
                first.display()
            )));
        }
    }
    let m = read_manifest(first)?;
    if m.study_sha256.is_empty() {
        return Err(HarnessError::input(format!(
            "{}: sweep.json has no study_sha256 (written by a gaitlab before 0.2): run the study again",
            first.join("sweep.json").display()
        )));
    }
    // The output: new, empty, or an earlier merge of this study (replaced when complete).
    let replace = match std::fs::read_dir(out).map(|mut rd| rd.next().is_none()) {
        Err(_) => false,
        Ok(true) => true,
        Ok(false) => match read_manifest(out) {
            Ok(o) if o.study_sha256 == m.study_sha256 => true,
            _ => {
                return Err(HarnessError::input(format!(
                    "{}: the folder exists and is not a merge of this study: give -o a new or empty folder",
                    out.display()
                )));
            }
        },
    };
    // Every case of every shard checked before anything is written.
    let mut sources: BTreeMap<String, PathBuf> = BTreeMap::new();
    for d in dirs {
        let cases = d.join("cases");
        let rd = std::fs::read_dir(&cases)
            .map_err(|e| HarnessError::input(format!("{}: {e}", cases.display())))?;
        let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
        entries.sort();
        for case in entries {
            let id = case
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if !m.cases.iter().any(|row| row.get("id") == Some(&id)) {
                return Err(HarnessError::input(format!(
                    "{}: case {id} is not a case of the study \"{}\"",
                    case.display(),
                    m.name
                )));
            }
            if !case_complete(&case) {
                continue;
            }
            check_case(d, &m, &id)?;
            sources.entry(id).or_insert(case);
        }
    }
    let missing: Vec<String> = m
        .cases
        .iter()
        .filter_map(|row| row.get("id"))
        .filter(|id| !sources.contains_key(*id))
        .cloned()
        .collect();
    if !missing.is_empty() {
        return Err(HarnessError::input(format!(
            "gaitlab sweep merge: {} of {} cases of the study \"{}\" are in none of the shard folders ({}): run every shard, then merge all their folders",
            missing.len(),
            m.cases.len(),
            m.name,
            missing.join(", ")
        )));
    }
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| HarnessError::io(parent, e))?;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "merge".into());
    let temp = parent.join(format!(".{name}.{}.merge.partial", std::process::id()));
    let _ = std::fs::remove_dir_all(&temp);
    let built = (|| {
        std::fs::create_dir_all(temp.join("cases")).map_err(|e| HarnessError::io(&temp, e))?;
        write_atomic(&temp.join("sweep.json"), &manifest_text)?;
        for (id, case) in &sources {
            let target = temp.join("cases").join(id);
            std::fs::create_dir_all(&target).map_err(|e| HarnessError::io(&target, e))?;
            let rd = std::fs::read_dir(case).map_err(|e| HarnessError::io(case, e))?;
            let mut files: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
            files.sort();
            for f in files {
                let bytes = std::fs::read(&f).map_err(|e| HarnessError::io(&f, e))?;
                write_atomic(&target.join(f.file_name().unwrap_or_default()), &bytes)?;
            }
        }
        finalize(&temp)
    })();
    let report = match built {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&temp);
            return Err(e);
        }
    };
    if replace {
        std::fs::remove_dir_all(out).map_err(|e| HarnessError::io(out, e))?;
    }
    std::fs::rename(&temp, out).map_err(|e| {
        let _ = std::fs::remove_dir_all(&temp);
        HarnessError::io(out, e)
    })?;
    // The report names the folder the tables are in now.
    Ok(report.replace(&temp.display().to_string(), &out.display().to_string()))
}
