//! `--shard K/N`: a deterministic, balanced slice of a work list, and K/N
//! from a scheduler's environment (SLURM job arrays, Kubernetes Indexed
//! Jobs, GitLab parallel jobs).

use std::collections::BTreeMap;

/// Shard K of N (K in 1..=N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, 1-based.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// Parses `K/N` with 1 ≤ K ≤ N.
    fn from_str(s: &str) -> Result<Shard, String> {
        let (k, n) = s.split_once('/').ok_or_else(|| format!("`{s}`: write the shard as K/N, e.g. 2/4"))?;
        let num = |x: &str| x.trim().parse::<usize>().map_err(|_| format!("`{s}`: `{x}` is not a whole number"));
        Shard::new(num(k)?, num(n)?).map_err(|e| format!("`{s}`: {e}"))
    }
}

impl Shard {
    /// Shard `index` of `count`, checked: 1 ≤ index ≤ count.
    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 || index == 0 || index > count {
            return Err(format!("shard {index}/{count}: K must be in 1..=N and N ≥ 1"));
        }
        Ok(Shard { index, count })
    }

    /// The shard named by a scheduler's environment (`var` looks a
    /// variable up), in this order: SLURM job arrays
    /// (`SLURM_ARRAY_TASK_ID` with `SLURM_ARRAY_TASK_COUNT`, or with
    /// `SLURM_ARRAY_TASK_MIN`/`MAX` for arrays that do not start at 1);
    /// Kubernetes Indexed Jobs (`JOB_COMPLETION_INDEX`, 0-based, with the
    /// count `count` from `--shard-count` or `MECHLAB_SHARD_COUNT`); GitLab
    /// parallel jobs (`CI_NODE_INDEX`, 1-based, `CI_NODE_TOTAL`).
    /// `Ok(None)` when none is set.
    pub fn from_env(var: &dyn Fn(&str) -> Option<String>, count: Option<usize>) -> Result<Option<Shard>, String> {
        let num = |name: &str| -> Result<Option<usize>, String> {
            match var(name).filter(|v| !v.trim().is_empty()) {
                None => Ok(None),
                Some(v) => v.trim().parse().map(Some).map_err(|_| format!("{name} = `{v}` is not a whole number")),
            }
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            // Slurm sets _MIN, _MAX, _STEP and _COUNT with every array task;
            // `--array=0-6:2` runs ids 0, 2, 4, 6 as shards 1..=4.
            let min = num("SLURM_ARRAY_TASK_MIN")?.ok_or("SLURM_ARRAY_TASK_ID is set without SLURM_ARRAY_TASK_MIN")?;
            let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            let n = match (num("SLURM_ARRAY_TASK_COUNT")?, num("SLURM_ARRAY_TASK_MAX")?) {
                (Some(n), _) => n,
                (None, Some(max)) if max >= min => (max - min) / step + 1,
                _ => return Err("SLURM_ARRAY_TASK_ID is set without SLURM_ARRAY_TASK_COUNT or SLURM_ARRAY_TASK_MAX".into()),
            };
            if id < min || (id - min) % step != 0 {
                return Err(format!("SLURM_ARRAY_TASK_ID = {id} is not in the array {min}..:{step}"));
            }
            return Shard::new((id - min) / step + 1, n).map(Some).map_err(|e| format!("from SLURM_ARRAY_TASK_*: {e}"));
        }
        if let Some(i) = num("JOB_COMPLETION_INDEX")? {
            let n = match count {
                Some(n) => n,
                None => num("MECHLAB_SHARD_COUNT")?
                    .ok_or("JOB_COMPLETION_INDEX is set: give the number of shards with --shard-count N or MECHLAB_SHARD_COUNT (the Job's completions)")?,
            };
            return Shard::new(i + 1, n).map(Some).map_err(|e| format!("from JOB_COMPLETION_INDEX: {e}"));
        }
        if let (Some(k), Some(n)) = (num("CI_NODE_INDEX")?, num("CI_NODE_TOTAL")?) {
            return Shard::new(k, n).map(Some).map_err(|e| format!("from CI_NODE_INDEX/CI_NODE_TOTAL: {e}"));
        }
        Ok(None)
    }

    /// The positions (indices into a work list of `costs.len()` items) of
    /// this shard, ascending. Without costs (`None` entries all round), item
    /// p goes to shard p mod N + 1. With the last known wall time of some
    /// items, longest first goes to the least loaded shard (ties: lower
    /// position, lower shard); an item with no known time counts as the
    /// mean of the known ones. The same inputs give the same slices, and
    /// the N slices partition the list.
    pub fn select(&self, costs: &[Option<f64>]) -> Vec<usize> {
        let known: Vec<f64> = costs.iter().flatten().copied().filter(|c| c.is_finite() && *c >= 0.0).collect();
        if known.is_empty() {
            return (0..costs.len()).filter(|p| p % self.count == self.index - 1).collect();
        }
        let mean = known.iter().sum::<f64>() / known.len() as f64;
        let cost = |p: usize| costs[p].filter(|c| c.is_finite() && *c >= 0.0).unwrap_or(mean);
        let mut order: Vec<usize> = (0..costs.len()).collect();
        order.sort_by(|&a, &b| cost(b).total_cmp(&cost(a)).then(a.cmp(&b)));
        let mut load = vec![0.0f64; self.count];
        let mut mine = Vec::new();
        for p in order {
            let s = (0..self.count).min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b))).expect("count ≥ 1");
            load[s] += cost(p);
            if s == self.index - 1 {
                mine.push(p);
            }
        }
        mine.sort_unstable();
        mine
    }
}

/// Last wall times by scene name from a previous `results.json`.
pub fn timings(previous: &crate::results::RunResults) -> BTreeMap<String, f64> {
    previous.scenes.iter().map(|s| (s.name.clone(), s.wall_time_s)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: BTreeMap<String, String> = pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        move |k| m.get(k).cloned()
    }

    #[test]
    fn shards_partition_the_list_with_and_without_timings() {
        let costs: Vec<Option<f64>> = vec![Some(9.0), Some(1.0), None, Some(4.0), Some(4.0), Some(2.0), Some(7.0)];
        for with_costs in [false, true] {
            let c: Vec<Option<f64>> = if with_costs { costs.clone() } else { vec![None; costs.len()] };
            let mut seen = vec![0; c.len()];
            let mut loads = Vec::new();
            for k in 1..=3 {
                let mine = Shard::new(k, 3).unwrap().select(&c);
                assert_eq!(mine, Shard::new(k, 3).unwrap().select(&c), "deterministic");
                loads.push(mine.iter().map(|&p| c[p].unwrap_or(4.5)).sum::<f64>());
                for p in mine {
                    seen[p] += 1;
                }
            }
            assert!(seen.iter().all(|&n| n == 1), "{seen:?}");
            if with_costs {
                // Known mean 4.5 for the unknown item; total 31.5 over 3 shards:
                // longest first to the least loaded: 9→A, 7→B, 4.5→C, 4→C,
                // 4→B, 2→C, 1→A: loads {10, 11, 10.5}.
                let mut l = loads.clone();
                l.sort_by(f64::total_cmp);
                assert_eq!(l, vec![10.0, 10.5, 11.0], "{loads:?}");
            }
        }
    }

    #[test]
    fn shard_from_each_scheduler_environment() {
        let get = |pairs: &[(&str, &str)], n| Shard::from_env(&env(pairs), n);
        assert_eq!(get(&[], None), Ok(None));
        assert_eq!(get(&[("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_COUNT", "4"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_MAX", "4")], None), Ok(Some(Shard { index: 2, count: 4 })));
        // An array 0-3: task 0 is shard 1; an array 0-6:2: task 4 is shard 3 of 4.
        assert_eq!(get(&[("SLURM_ARRAY_TASK_ID", "0"), ("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_MAX", "3")], None), Ok(Some(Shard { index: 1, count: 4 })));
        assert_eq!(get(&[("SLURM_ARRAY_TASK_ID", "4"), ("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_MAX", "6"), ("SLURM_ARRAY_TASK_STEP", "2")], None), Ok(Some(Shard { index: 3, count: 4 })));
        assert!(get(&[("SLURM_ARRAY_TASK_ID", "1")], None).is_err());
        assert_eq!(get(&[("JOB_COMPLETION_INDEX", "2")], Some(3)), Ok(Some(Shard { index: 3, count: 3 })));
        assert_eq!(get(&[("JOB_COMPLETION_INDEX", "0"), ("MECHLAB_SHARD_COUNT", "5")], None), Ok(Some(Shard { index: 1, count: 5 })));
        assert!(get(&[("JOB_COMPLETION_INDEX", "0")], None).unwrap_err().contains("--shard-count"));
        assert_eq!(get(&[("CI_NODE_INDEX", "3"), ("CI_NODE_TOTAL", "3")], None), Ok(Some(Shard { index: 3, count: 3 })));
        assert!(get(&[("CI_NODE_INDEX", "4"), ("CI_NODE_TOTAL", "3")], None).is_err());
        assert_eq!("2/5".parse::<Shard>(), Ok(Shard { index: 2, count: 5 }));
        assert!("0/5".parse::<Shard>().is_err() && "6/5".parse::<Shard>().is_err() && "x".parse::<Shard>().is_err());
    }
}
