-- The yard's records: one schema for SQLite and PostgreSQL (types both accept; BYTEA has
-- NUMERIC affinity in SQLite, which stores blobs as they are).

-- The queue: one row per plate of a delivery, from added to done.
CREATE TABLE plates (
    entry TEXT PRIMARY KEY,
    plate_id TEXT NOT NULL,
    heat_number TEXT,
    grade TEXT,
    delivery TEXT,
    length_mm DOUBLE PRECISION NOT NULL,
    width_mm DOUBLE PRECISION NOT NULL,
    thickness_mm DOUBLE PRECISION NOT NULL,
    standard TEXT NOT NULL,
    class TEXT,
    probe TEXT NOT NULL,
    mission_name TEXT NOT NULL,
    mission_yaml TEXT NOT NULL,
    expected_s DOUBLE PRECISION NOT NULL,
    added_utc TEXT NOT NULL,
    -- queued | running | done
    state TEXT NOT NULL,
    -- The crawler planned for it (queued) or inspecting it (running), and why.
    crawler TEXT,
    explanation TEXT,
    -- The attempt under way: the run id a crawler uploads under.
    attempt TEXT,
    started_utc TEXT,
    -- The run that completed it, and its verdict.
    done_run TEXT,
    verdict TEXT
);
CREATE INDEX plates_by_plate ON plates (plate_id);
CREATE INDEX plates_by_heat ON plates (heat_number);

-- Crawlers that have joined: their kit as they announced it, and when last seen.
CREATE TABLE crawlers (
    name TEXT PRIMARY KEY,
    kit_json TEXT NOT NULL,
    online BIGINT NOT NULL,
    joined_utc TEXT NOT NULL,
    last_seen_utc TEXT NOT NULL
);

-- Every run uploaded, completed or not, exactly once (its id is the attempt's).
CREATE TABLE runs (
    run_id TEXT PRIMARY KEY,
    entry TEXT NOT NULL,
    plate_id TEXT NOT NULL,
    heat_number TEXT,
    crawler TEXT NOT NULL,
    mission_name TEXT NOT NULL,
    completed BIGINT NOT NULL,
    stop_kind TEXT NOT NULL,
    verdict TEXT NOT NULL,
    coverage_percent DOUBLE PRECISION,
    started_utc TEXT NOT NULL,
    finished_utc TEXT NOT NULL,
    received_utc TEXT NOT NULL,
    summary_json TEXT NOT NULL
);
CREATE INDEX runs_by_plate ON runs (plate_id);
CREATE INDEX runs_by_heat ON runs (heat_number);

-- The documents of each run (report.html, evaluation.json, journal.jsonl, results.nde, ...).
CREATE TABLE documents (
    run_id TEXT NOT NULL,
    name TEXT NOT NULL,
    content BYTEA NOT NULL,
    PRIMARY KEY (run_id, name)
);

-- What the office did and why: assignments, crawlers lost and back, refusals.
CREATE TABLE events (
    seq BIGINT PRIMARY KEY,
    utc TEXT NOT NULL,
    kind TEXT NOT NULL,
    entry TEXT,
    crawler TEXT,
    text TEXT NOT NULL
);
