//! Person memory: who the robot has met, how each interaction went, and each person's dialogue
//! session, in a SQLite file (WAL mode; one transaction per turn, so a crash loses at most the
//! turn in progress).

use std::path::Path;

use rusqlite::{Connection, OptionalExtension, params};

use super::mind::{Mood, State};

/// A memory failure: the file could not be opened, migrated, read or written.
#[derive(Debug, thiserror::Error)]
pub enum MemoryError {
    #[error("person memory {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("person memory {path}: {source}")]
    Sql {
        path: String,
        #[source]
        source: rusqlite::Error,
    },
    /// The file is damaged (SQLite's `quick_check` found a problem): it is neither used nor
    /// written, so nothing more is lost.
    #[error(
        "person memory {path} is damaged ({detail}); it was not used. Recover what it holds with \
         `sqlite3 {path} .recover | sqlite3 recovered.sqlite`, then move recovered.sqlite in its \
         place (or move the file away to start afresh)"
    )]
    Corrupt { path: String, detail: String },
    /// The file was written by a newer adverb.
    #[error("person memory {path}: schema version {found} is newer than this adverb's {known}")]
    TooNew {
        path: String,
        found: i64,
        known: i64,
    },
}

/// The schema, one migration per version; `user_version` says how many have run.
const MIGRATIONS: &[&str] = &[
    // 1: people, interactions, and the turns of each.
    "CREATE TABLE person (
        id INTEGER PRIMARY KEY,
        name TEXT NOT NULL UNIQUE,
        first_seen TEXT NOT NULL,
        last_seen TEXT NOT NULL,
        face_ref TEXT
    );
    CREATE TABLE interaction (
        id INTEGER PRIMARY KEY,
        person_id INTEGER NOT NULL REFERENCES person(id),
        started TEXT NOT NULL,
        ended TEXT,
        turns INTEGER NOT NULL DEFAULT 0,
        keywords TEXT NOT NULL DEFAULT '',
        emotion TEXT NOT NULL,
        intensity REAL NOT NULL,
        physical TEXT NOT NULL
    );
    CREATE TABLE turn (
        interaction_id INTEGER NOT NULL REFERENCES interaction(id),
        n INTEGER NOT NULL,
        at TEXT NOT NULL,
        input TEXT,
        reply TEXT,
        PRIMARY KEY (interaction_id, n)
    );",
    // 2: the dialogue session's predicates per person (name, topic, … the chatbot keeps).
    "CREATE TABLE predicate (
        person_id INTEGER NOT NULL REFERENCES person(id),
        name TEXT NOT NULL,
        value TEXT NOT NULL,
        PRIMARY KEY (person_id, name)
    );",
    // 3: each turn's state and what the robot did (NULL in turns recorded before it).
    "ALTER TABLE turn ADD COLUMN emotion TEXT;
    ALTER TABLE turn ADD COLUMN intensity REAL;
    ALTER TABLE turn ADD COLUMN region TEXT;
    ALTER TABLE turn ADD COLUMN physical TEXT;
    ALTER TABLE turn ADD COLUMN bpm REAL;
    ALTER TABLE turn ADD COLUMN motion TEXT;
    ALTER TABLE turn ADD COLUMN chain TEXT;",
];

/// One turn to remember (its state after the turn is given beside it).
#[derive(Debug, Clone, Default)]
pub struct TurnRecord<'a> {
    pub input: Option<&'a str>,
    pub reply: Option<&'a str>,
    /// Triggers and actions that fired.
    pub keywords: Vec<String>,
    /// The state's region name (`annoyance`).
    pub region: &'a str,
    /// The heartbeat.
    pub bpm: f64,
    /// The motion played, if any.
    pub motion: Option<&'a str>,
    /// Its chain, as `--effect` stages joined by ` | `.
    pub chain: Option<&'a str>,
}

/// A remembered turn, with the state it left (the state is `None` for turns recorded before
/// the memory kept it, schema version 3).
#[derive(Debug, Clone, PartialEq)]
pub struct PastTurn {
    pub person: String,
    /// The interaction's id, and the turn's number within it (from 1).
    pub interaction: i64,
    pub n: i64,
    /// Seconds since the epoch.
    pub at: f64,
    pub input: Option<String>,
    pub reply: Option<String>,
    pub state: Option<State>,
    pub region: Option<String>,
    pub bpm: Option<f64>,
    pub motion: Option<String>,
    pub chain: Option<String>,
}

/// One remembered exchange: the user's sentence and the chatbot's reply.
pub type Exchange = (Option<String>, Option<String>);

/// A remembered interaction.
#[derive(Debug, Clone, PartialEq)]
pub struct Interaction {
    pub id: i64,
    pub person: String,
    pub started: String,
    pub ended: Option<String>,
    pub turns: i64,
    pub keywords: Vec<String>,
    pub state: State,
}

/// Where adverb keeps what it learns about people (memory, enrolled faces) unless told: see
/// [`adverb_limits::data_dir`].
pub fn default_data_dir() -> std::path::PathBuf {
    adverb_limits::data_dir()
}

/// The person memory file.
pub struct Memory {
    db: Connection,
    path: String,
}

fn now() -> String {
    // Seconds since the epoch, with milliseconds: sortable, and no time-zone questions.
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    format!("{}.{:03}", t.as_secs(), t.subsec_millis())
}

/// How long a write waits for another session's turn to be written.
const BUSY_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// Every write takes the write lock when it begins, so two sessions queue (the busy wait)
/// instead of both reading first and one failing when it upgrades to write.
const WRITE: rusqlite::TransactionBehavior = rusqlite::TransactionBehavior::Immediate;

impl Memory {
    /// Opens (creating if needed) the memory at `path` and brings its schema up to date. The
    /// file is private to the user (0600): it holds what people said (SQLite gives its
    /// journal the same mode).
    pub fn open(path: &Path) -> Result<Memory, MemoryError> {
        let shown = path.display().to_string();
        adverb_limits::private_file(path, false).map_err(|source| MemoryError::Io {
            path: shown.clone(),
            source,
        })?;
        let err = |source| MemoryError::Sql {
            path: shown.clone(),
            source,
        };
        let db = Connection::open(path).map_err(err)?;
        // Another session on the same file (a second `chat`, the studio) holds the write lock
        // for one turn at a time: wait for it rather than fail with "database is locked".
        db.busy_timeout(BUSY_WAIT).map_err(err)?;
        // A damaged file is refused before anything reads or writes it.
        let check: Result<String, _> = db.query_row("PRAGMA quick_check", [], |r| r.get(0));
        match check {
            Ok(ok) if ok == "ok" => {}
            Ok(detail) => {
                return Err(MemoryError::Corrupt {
                    path: shown,
                    detail,
                });
            }
            Err(e @ rusqlite::Error::SqliteFailure(f, _))
                if matches!(
                    f.code,
                    rusqlite::ErrorCode::DatabaseCorrupt | rusqlite::ErrorCode::NotADatabase
                ) =>
            {
                return Err(MemoryError::Corrupt {
                    path: shown,
                    detail: e.to_string(),
                });
            }
            Err(e) => return Err(err(e)),
        }
        db.pragma_update(None, "journal_mode", "WAL").map_err(err)?;
        db.pragma_update(None, "synchronous", "NORMAL")
            .map_err(err)?;
        db.pragma_update(None, "foreign_keys", "ON").map_err(err)?;
        let mut memory = Memory { db, path: shown };
        memory.migrate()?;
        Ok(memory)
    }

    fn err(&self) -> impl Fn(rusqlite::Error) -> MemoryError + '_ {
        |source| MemoryError::Sql {
            path: self.path.clone(),
            source,
        }
    }

    /// The schema version of the file.
    pub fn version(&self) -> Result<i64, MemoryError> {
        self.db
            .pragma_query_value(None, "user_version", |r| r.get(0))
            .map_err(self.err())
    }

    fn migrate(&mut self) -> Result<(), MemoryError> {
        let known = MIGRATIONS.len() as i64;
        let found = self.version()?;
        if found > known {
            return Err(MemoryError::TooNew {
                path: self.path.clone(),
                found,
                known,
            });
        }
        for (i, sql) in MIGRATIONS.iter().enumerate().skip(found as usize) {
            let path = self.path.clone();
            let err = |source| MemoryError::Sql {
                path: path.clone(),
                source,
            };
            let tx = self.db.transaction_with_behavior(WRITE).map_err(err)?;
            tx.execute_batch(sql).map_err(err)?;
            tx.pragma_update(None, "user_version", i as i64 + 1)
                .map_err(err)?;
            tx.commit().map_err(err)?;
        }
        Ok(())
    }

    fn person_id(&self, name: &str) -> Result<Option<i64>, MemoryError> {
        self.db
            .query_row("SELECT id FROM person WHERE name = ?1", [name], |r| {
                r.get(0)
            })
            .optional()
            .map_err(self.err())
    }

    /// Remembers `name` (if new) with a reference to their enrolled face data.
    pub fn enrol(&mut self, name: &str, face_ref: &str) -> Result<(), MemoryError> {
        let t = now();
        self.db
            .execute(
                "INSERT INTO person (name, first_seen, last_seen, face_ref) VALUES (?1, ?2, ?2, ?3)
                 ON CONFLICT(name) DO UPDATE SET face_ref = ?3",
                params![name, t, face_ref],
            )
            .map(|_| ())
            .map_err(self.err())
    }

    /// The enrolled face data reference of `name`, if any.
    pub fn face_ref(&self, name: &str) -> Result<Option<String>, MemoryError> {
        self.db
            .query_row("SELECT face_ref FROM person WHERE name = ?1", [name], |r| {
                r.get(0)
            })
            .optional()
            .map(Option::flatten)
            .map_err(self.err())
    }

    /// Starts an interaction with `name` (remembering them if new) in `state`; returns its id.
    pub fn begin(&mut self, name: &str, state: &State) -> Result<i64, MemoryError> {
        let path = self.path.clone();
        let err = |source| MemoryError::Sql {
            path: path.clone(),
            source,
        };
        let t = now();
        let tx = self.db.transaction_with_behavior(WRITE).map_err(err)?;
        tx.execute(
            "INSERT INTO person (name, first_seen, last_seen) VALUES (?1, ?2, ?2)
             ON CONFLICT(name) DO UPDATE SET last_seen = ?2",
            params![name, t],
        )
        .map_err(err)?;
        let person: i64 = tx
            .query_row("SELECT id FROM person WHERE name = ?1", [name], |r| {
                r.get(0)
            })
            .map_err(err)?;
        tx.execute(
            "INSERT INTO interaction (person_id, started, emotion, intensity, physical)
             VALUES (?1, ?2, ?3, ?4, ?5)",
            params![
                person,
                t,
                state.mood.emotion,
                state.mood.intensity,
                state.physical
            ],
        )
        .map_err(err)?;
        let id = tx.last_insert_rowid();
        tx.commit().map_err(err)?;
        Ok(id)
    }

    /// Records one turn of interaction `id` and the state it left, in one transaction.
    pub fn record_turn(
        &mut self,
        id: i64,
        turn: &TurnRecord<'_>,
        state: &State,
    ) -> Result<(), MemoryError> {
        let path = self.path.clone();
        let err = |source| MemoryError::Sql {
            path: path.clone(),
            source,
        };
        let tx = self.db.transaction_with_behavior(WRITE).map_err(err)?;
        let (turns, keywords): (i64, String) = tx
            .query_row(
                "SELECT turns, keywords FROM interaction WHERE id = ?1",
                [id],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .map_err(err)?;
        let mut all: Vec<&str> = keywords.split(',').filter(|k| !k.is_empty()).collect();
        for k in &turn.keywords {
            if !all.contains(&k.as_str()) {
                all.push(k);
            }
        }
        tx.execute(
            "INSERT INTO turn (interaction_id, n, at, input, reply, emotion, intensity, region,
             physical, bpm, motion, chain)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
            params![
                id,
                turns + 1,
                now(),
                turn.input,
                turn.reply,
                state.mood.emotion,
                state.mood.intensity,
                turn.region,
                state.physical,
                turn.bpm,
                turn.motion,
                turn.chain
            ],
        )
        .map_err(err)?;
        tx.execute(
            "UPDATE interaction SET turns = ?2, keywords = ?3, emotion = ?4, intensity = ?5,
             physical = ?6 WHERE id = ?1",
            params![
                id,
                turns + 1,
                all.join(","),
                state.mood.emotion,
                state.mood.intensity,
                state.physical
            ],
        )
        .map_err(err)?;
        tx.execute(
            "UPDATE person SET last_seen = ?2 WHERE id = (SELECT person_id FROM interaction WHERE id = ?1)",
            params![id, now()],
        )
        .map_err(err)?;
        tx.commit().map_err(err)
    }

    /// Ends interaction `id` in `state`.
    pub fn end(&mut self, id: i64, state: &State) -> Result<(), MemoryError> {
        self.db
            .execute(
                "UPDATE interaction SET ended = ?2, emotion = ?3, intensity = ?4, physical = ?5
                 WHERE id = ?1",
                params![
                    id,
                    now(),
                    state.mood.emotion,
                    state.mood.intensity,
                    state.physical
                ],
            )
            .map(|_| ())
            .map_err(self.err())
    }

    /// The most recent interaction with `name`, ended or not.
    pub fn last_interaction(&self, name: &str) -> Result<Option<Interaction>, MemoryError> {
        self.db
            .query_row(
                "SELECT i.id, p.name, i.started, i.ended, i.turns, i.keywords, i.emotion,
                        i.intensity, i.physical
                 FROM interaction i JOIN person p ON p.id = i.person_id
                 WHERE p.name = ?1 ORDER BY i.id DESC LIMIT 1",
                [name],
                |r| {
                    let keywords: String = r.get(5)?;
                    Ok(Interaction {
                        id: r.get(0)?,
                        person: r.get(1)?,
                        started: r.get(2)?,
                        ended: r.get(3)?,
                        turns: r.get(4)?,
                        keywords: keywords
                            .split(',')
                            .filter(|k| !k.is_empty())
                            .map(String::from)
                            .collect(),
                        state: State {
                            mood: Mood {
                                emotion: r.get(6)?,
                                intensity: r.get(7)?,
                            },
                            physical: r.get(8)?,
                        },
                    })
                },
            )
            .optional()
            .map_err(self.err())
    }

    /// The user's sentences and the replies of interaction `id`, in order.
    pub fn turns(&self, id: i64) -> Result<Vec<Exchange>, MemoryError> {
        let mut q = self
            .db
            .prepare("SELECT input, reply FROM turn WHERE interaction_id = ?1 ORDER BY n")
            .map_err(self.err())?;
        let rows = q
            .query_map([id], |r| Ok((r.get(0)?, r.get(1)?)))
            .map_err(self.err())?;
        rows.collect::<Result<_, _>>().map_err(self.err())
    }

    /// Every remembered turn, oldest first: of everyone, or of `person` only.
    pub fn history(&self, person: Option<&str>) -> Result<Vec<PastTurn>, MemoryError> {
        let mut q = self
            .db
            .prepare(
                "SELECT p.name, t.interaction_id, t.n, t.at, t.input, t.reply, t.emotion,
                        t.intensity, t.region, t.physical, t.bpm, t.motion, t.chain
                 FROM turn t JOIN interaction i ON i.id = t.interaction_id
                             JOIN person p ON p.id = i.person_id
                 WHERE ?1 IS NULL OR p.name = ?1
                 ORDER BY t.interaction_id, t.n",
            )
            .map_err(self.err())?;
        let rows = q
            .query_map([person], |r| {
                let at: String = r.get(3)?;
                let emotion: Option<String> = r.get(6)?;
                let intensity: Option<f64> = r.get(7)?;
                let physical: Option<String> = r.get(9)?;
                let state = match (emotion, intensity, physical) {
                    (Some(emotion), Some(intensity), Some(physical)) => Some(State {
                        mood: Mood { emotion, intensity },
                        physical,
                    }),
                    _ => None,
                };
                Ok(PastTurn {
                    person: r.get(0)?,
                    interaction: r.get(1)?,
                    n: r.get(2)?,
                    at: at.parse().unwrap_or(0.0),
                    input: r.get(4)?,
                    reply: r.get(5)?,
                    state,
                    region: r.get(8)?,
                    bpm: r.get(10)?,
                    motion: r.get(11)?,
                    chain: r.get(12)?,
                })
            })
            .map_err(self.err())?;
        rows.collect::<Result<_, _>>().map_err(self.err())
    }

    /// Sets a dialogue predicate of `name` (the person must be known).
    pub fn set_predicate(&mut self, name: &str, key: &str, value: &str) -> Result<(), MemoryError> {
        let Some(person) = self.person_id(name)? else {
            return Ok(());
        };
        self.db
            .execute(
                "INSERT INTO predicate (person_id, name, value) VALUES (?1, ?2, ?3)
                 ON CONFLICT(person_id, name) DO UPDATE SET value = ?3",
                params![person, key, value],
            )
            .map(|_| ())
            .map_err(self.err())
    }

    /// Every dialogue predicate of `name`.
    pub fn predicates(&self, name: &str) -> Result<Vec<(String, String)>, MemoryError> {
        let mut q = self
            .db
            .prepare(
                "SELECT d.name, d.value FROM predicate d JOIN person p ON p.id = d.person_id
                 WHERE p.name = ?1 ORDER BY d.name",
            )
            .map_err(self.err())?;
        let rows = q
            .query_map([name], |r| Ok((r.get(0)?, r.get(1)?)))
            .map_err(self.err())?;
        rows.collect::<Result<_, _>>().map_err(self.err())
    }
}
