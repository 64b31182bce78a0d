//! Which runs of a plan one process executes: shard `I/N` holds the runs whose position `k`
//! in the plan has `k mod N = I` (interleaved, so every shard gets cheap and costly runs
//! alike). `I` and `N` come from `--shard I/N`, from a Slurm job array
//! (`SLURM_ARRAY_TASK_ID`, less `SLURM_ARRAY_TASK_MIN`, of `SLURM_ARRAY_TASK_COUNT`), or from
//! a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX`, with `--shards N`).

/// Why the shard could not be determined.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShardError {
    #[error("--shard {text:?}: write I/N with 0 ≤ I < N, e.g. --shard 0/4")]
    Syntax { text: String },
    #[error("{name}={value}: {message}")]
    Environment {
        name: &'static str,
        value: String,
        message: String,
    },
}

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Every run.
    pub const ALL: Self = Self { index: 0, count: 1 };

    /// Parses `I/N`.
    pub fn parse(text: &str) -> Result<Self, ShardError> {
        let syntax = || ShardError::Syntax {
            text: text.to_string(),
        };
        let (i, n) = text.split_once('/').ok_or_else(syntax)?;
        let index: usize = i.trim().parse().map_err(|_| syntax())?;
        let count: usize = n.trim().parse().map_err(|_| syntax())?;
        if index >= count {
            return Err(syntax());
        }
        Ok(Self { index, count })
    }

    /// The shard from `--shard`, else from the environment of a Slurm array task or a
    /// Kubernetes Indexed Job (`shards` is `--shards`), else every run.
    pub fn resolve(
        explicit: Option<&str>,
        shards: Option<usize>,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<Self, ShardError> {
        if let Some(text) = explicit {
            return Self::parse(text);
        }
        let number = |name: &'static str| -> Result<Option<usize>, ShardError> {
            env(name)
                .map(|value| {
                    value.trim().parse().map_err(|_| ShardError::Environment {
                        name,
                        value: value.clone(),
                        message: "not a whole number".into(),
                    })
                })
                .transpose()
        };
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let count = match (number("SLURM_ARRAY_TASK_COUNT")?, shards) {
                (_, Some(n)) | (Some(n), None) => n,
                (None, None) => {
                    return Err(ShardError::Environment {
                        name: "SLURM_ARRAY_TASK_ID",
                        value: id.to_string(),
                        message: "SLURM_ARRAY_TASK_COUNT is not set: pass --shards N".into(),
                    });
                }
            };
            return in_range("SLURM_ARRAY_TASK_ID", id, id.checked_sub(min), count);
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let Some(count) = shards else {
                return Err(ShardError::Environment {
                    name: "JOB_COMPLETION_INDEX",
                    value: index.to_string(),
                    message: "the number of shards is not known: pass --shards N (the Job's \
                              completions)"
                        .into(),
                });
            };
            return in_range("JOB_COMPLETION_INDEX", index, Some(index), count);
        }
        Ok(Self::ALL)
    }

    /// Whether the run at position `k` of the plan is in this shard.
    pub fn holds(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

fn in_range(
    name: &'static str,
    value: usize,
    index: Option<usize>,
    count: usize,
) -> Result<Shard, ShardError> {
    match index {
        Some(index) if index < count => Ok(Shard { index, count }),
        _ => Err(ShardError::Environment {
            name,
            value: value.to_string(),
            message: format!(
                "outside the {count} shards (0 to {})",
                count.saturating_sub(1)
            ),
        }),
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&str, &str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            vars.iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn explicit_slurm_and_kubernetes_shards() {
        assert_eq!(
            Shard::resolve(Some("2/4"), None, env(&[])),
            Ok(Shard { index: 2, count: 4 })
        );
        // `--array=1-4`: task ids 1…4 are shards 0…3.
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(
            Shard::resolve(None, None, env(&slurm)),
            Ok(Shard { index: 2, count: 4 })
        );
        assert_eq!(
            Shard::resolve(None, Some(8), env(&[("JOB_COMPLETION_INDEX", "7")])),
            Ok(Shard { index: 7, count: 8 })
        );
        assert_eq!(Shard::resolve(None, None, env(&[])), Ok(Shard::ALL));
    }

    #[test]
    fn bad_shards_say_what_to_give() {
        let e = |explicit, shards, vars: &[(&str, &str)]| {
            Shard::resolve(explicit, shards, env(vars))
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        assert!(e(Some("4/4"), None, &[]).contains("0 ≤ I < N"));
        assert!(e(Some("x"), None, &[]).contains("write I/N"));
        assert!(e(None, None, &[("JOB_COMPLETION_INDEX", "1")]).contains("--shards N"));
        assert!(e(None, Some(2), &[("JOB_COMPLETION_INDEX", "2")]).contains("outside the 2"));
        assert!(e(None, None, &[("SLURM_ARRAY_TASK_ID", "a")]).contains("not a whole number"));
    }

    #[test]
    fn shards_partition_the_runs() {
        let n = 4;
        for k in 0..20 {
            let holders = (0..n)
                .filter(|&index| Shard { index, count: n }.holds(k))
                .count();
            assert_eq!(holders, 1);
        }
    }
}
