-- Valet ledger schema on PostgreSQL, version 1: the same tables, columns and
-- rules as migrations/0001_init.sql (SQLite), in PostgreSQL's dialect. The
-- migration runner (server/store/pg_migrations.cc) applies this file in one
-- transaction and records the version in valet_schema inside it.

-- One row per car the lot has ever seen.
CREATE TABLE cars (
  car_id  TEXT    PRIMARY KEY,                       -- operator-visible name, e.g. "car-0"
  epoch   BIGINT  NOT NULL CHECK (epoch >= 1),       -- fencing token: bumped at every session (re)start
  lost    BOOLEAN NOT NULL DEFAULT false,            -- true while quarantined (stream lost)
  active  BOOLEAN NOT NULL DEFAULT true              -- false once handed over and gone
);

-- Every path ever granted. Rows are never deleted; state moves forward only.
CREATE TABLE grants (
  grant_id    BIGINT PRIMARY KEY,                    -- assigned by the ledger, increasing
  car_id      TEXT   NOT NULL REFERENCES cars(car_id),
  epoch       BIGINT NOT NULL,                       -- the car's epoch when granted
  path        TEXT   NOT NULL,                       -- vertex ids "1,6,10,13", where the car stood first
  state       TEXT   NOT NULL CHECK (state IN ('active', 'done', 'revoked')),
  granted_seq BIGINT NOT NULL                        -- audit seq of the 'grant' row
);

-- Who holds each vertex right now. Invariant 1 (exclusive) is this primary
-- key: a second holder of a vertex cannot be inserted, whatever the code does.
CREATE TABLE holds (
  vertex_id INTEGER PRIMARY KEY,                     -- lot vertex id
  holder    TEXT    NOT NULL,                        -- car id, or '#operator' for a block
  kind      TEXT    NOT NULL CHECK (kind IN ('reserved', 'occupied', 'quarantined', 'blocked')),
  grant_id  BIGINT  REFERENCES grants(grant_id),     -- the grant that reserved it; NULL for entry/blocks
  since_seq BIGINT  NOT NULL                         -- audit seq of the row that last changed this hold
);

-- Requests that had to wait. Requests granted or denied at once never
-- appear here, only in the audit log.
CREATE TABLE requests (
  request_id    BIGINT PRIMARY KEY,                  -- assigned by the ledger; FIFO order
  car_id        TEXT   NOT NULL REFERENCES cars(car_id),
  path          TEXT   NOT NULL,                     -- as in grants.path
  state         TEXT   NOT NULL CHECK (state IN ('waiting', 'granted', 'withdrawn')),
  grant_id      BIGINT REFERENCES grants(grant_id),  -- set when granted
  requested_seq BIGINT NOT NULL                      -- audit seq of the 'request' row
);

-- Append-only, hash-chained log of every change of state (invariant 6).
CREATE TABLE audit (
  seq        BIGINT  PRIMARY KEY,                    -- 1, 2, 3, … without gaps
  at_ms      BIGINT  NOT NULL,                       -- wall clock, ms since the Unix epoch (UTC)
  kind       TEXT    NOT NULL,                       -- request, grant, wait, deny, withdraw, enter, …
  car_id     TEXT,                                   -- the car concerned; NULL for lot-wide events
  vertex_id  INTEGER,                                -- the vertex concerned, if one
  grant_id   BIGINT,                                 -- the grant concerned, if one
  request_id BIGINT,                                 -- the request concerned, if one
  detail     TEXT    NOT NULL DEFAULT '',            -- kind-specific "key=value" text
  prev_hash  TEXT    NOT NULL,                       -- hex SHA-256 of the previous row (64 zeros for seq 1)
  hash       TEXT    NOT NULL                        -- hex SHA-256 of prev_hash and this row's canonical content
);

-- The audit log is append-only: UPDATE, DELETE and TRUNCATE are refused by
-- the database, whoever asks (the table owner included).
CREATE FUNCTION audit_is_append_only() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
  IF TG_OP = 'UPDATE' THEN
    RAISE EXCEPTION 'audit log is append-only: rows cannot be updated';
  END IF;
  RAISE EXCEPTION 'audit log is append-only: rows cannot be deleted';
END;
$$;

CREATE TRIGGER audit_is_append_only_update BEFORE UPDATE ON audit
  FOR EACH ROW EXECUTE FUNCTION audit_is_append_only();
CREATE TRIGGER audit_is_append_only_delete BEFORE DELETE ON audit
  FOR EACH ROW EXECUTE FUNCTION audit_is_append_only();
CREATE TRIGGER audit_is_append_only_truncate BEFORE TRUNCATE ON audit
  FOR EACH STATEMENT EXECUTE FUNCTION audit_is_append_only();
