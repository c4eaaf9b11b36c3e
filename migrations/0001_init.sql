-- Valet ledger schema, version 1: cars, grants, holds, waiting requests and
-- the audit log. The migration runner applies this file in one transaction
-- and records the version in PRAGMA user_version inside that transaction.

-- One row per car the lot has ever seen.
CREATE TABLE cars (
  car_id  TEXT    PRIMARY KEY,                       -- operator-visible name, e.g. "car-0"
  epoch   INTEGER NOT NULL CHECK (epoch >= 1),       -- fencing token: bumped at every session (re)start
  lost    INTEGER NOT NULL DEFAULT 0 CHECK (lost IN (0, 1)),   -- 1 while quarantined (stream lost)
  active  INTEGER NOT NULL DEFAULT 1 CHECK (active IN (0, 1))  -- 0 once handed over and gone
) STRICT;

-- Every path ever granted. Rows are never deleted; state moves forward only.
CREATE TABLE grants (
  grant_id    INTEGER PRIMARY KEY,                   -- assigned by the ledger, increasing
  car_id      TEXT    NOT NULL REFERENCES cars(car_id),
  epoch       INTEGER NOT NULL,                      -- the car's epoch when granted
  path        TEXT    NOT NULL,                      -- vertex ids "1,6,10,13", where the car stood first
  state       TEXT    NOT NULL CHECK (state IN ('active', 'done', 'revoked')),
  granted_seq INTEGER NOT NULL                       -- audit seq of the 'grant' row
) STRICT;

-- Who holds each vertex right now. Invariant 1 (exclusive) is this primary
-- key: a second holder of a vertex cannot be inserted, whatever the code does.
CREATE TABLE holds (
  vertex_id INTEGER PRIMARY KEY,                     -- lot vertex id
  holder    TEXT    NOT NULL,                        -- car id, or '#operator' for a block
  kind      TEXT    NOT NULL CHECK (kind IN ('reserved', 'occupied', 'quarantined', 'blocked')),
  grant_id  INTEGER REFERENCES grants(grant_id),     -- the grant that reserved it; NULL for entry/blocks
  since_seq INTEGER NOT NULL                         -- audit seq of the row that last changed this hold
) STRICT;

-- Requests that had to wait (invariant 4: FIFO among conflicting requests).
-- Requests granted or denied at once never appear here, only in the audit log.
CREATE TABLE requests (
  request_id    INTEGER PRIMARY KEY,                 -- assigned by the ledger; FIFO order
  car_id        TEXT    NOT NULL REFERENCES cars(car_id),
  path          TEXT    NOT NULL,                    -- as in grants.path
  state         TEXT    NOT NULL CHECK (state IN ('waiting', 'granted', 'withdrawn')),
  grant_id      INTEGER REFERENCES grants(grant_id), -- set when granted
  requested_seq INTEGER NOT NULL                     -- audit seq of the 'request' row
) STRICT;

-- Append-only, hash-chained log of every change of state (invariant 6).
CREATE TABLE audit (
  seq        INTEGER PRIMARY KEY,                    -- 1, 2, 3, … without gaps
  at_ms      INTEGER NOT NULL,                       -- wall clock, ms since the Unix epoch (UTC)
  kind       TEXT    NOT NULL,                       -- request, grant, wait, deny, withdraw, enter, arrive, release, …
  car_id     TEXT,                                   -- the car concerned; NULL for lot-wide events
  vertex_id  INTEGER,                                -- the vertex concerned, if one
  grant_id   INTEGER,                                -- the grant concerned, if one
  request_id INTEGER,                                -- the request concerned, if one
  detail     TEXT    NOT NULL DEFAULT '',            -- kind-specific "key=value" text, e.g. "path=1,6,10"
  prev_hash  TEXT    NOT NULL,                       -- hex SHA-256 of the previous row (64 zeros for seq 1)
  hash       TEXT    NOT NULL                        -- hex SHA-256 of prev_hash and this row's canonical content
) STRICT;

CREATE TRIGGER audit_is_append_only_update BEFORE UPDATE ON audit
BEGIN
  SELECT RAISE(ABORT, 'audit log is append-only: rows cannot be updated');
END;

CREATE TRIGGER audit_is_append_only_delete BEFORE DELETE ON audit
BEGIN
  SELECT RAISE(ABORT, 'audit log is append-only: rows cannot be deleted');
END;
