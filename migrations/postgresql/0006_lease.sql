-- Version 6 (PostgreSQL only; SQLite has one server per file): which of the
-- valet-server processes on this database is active (issue 17).
-- The active holds the lease row until expires_at and renews it; a standby
-- takes it over once it has lapsed, bumping epoch. Every write transaction
-- of the active first calls valet_check_fence(its epoch), which holds the
-- row FOR SHARE until that transaction ends: a take-over waits for a commit
-- in flight, and a deposed active's later writes are refused (SQLSTATE VF001).
CREATE TABLE lease (
  id         INTEGER     PRIMARY KEY CHECK (id = 1),
  epoch      BIGINT      NOT NULL CHECK (epoch >= 0),  -- fencing epoch: 0 before any active, +1 per take-over
  holder     TEXT        NOT NULL,                     -- the active's gRPC address ('' before any)
  expires_at TIMESTAMPTZ NOT NULL                      -- the database's clock; the lease lapses then
);
INSERT INTO lease(id, epoch, holder, expires_at) VALUES (1, 0, '', '-infinity');

CREATE FUNCTION valet_check_fence(expected BIGINT) RETURNS void LANGUAGE plpgsql AS $$
DECLARE
  l lease%ROWTYPE;
BEGIN
  SELECT * INTO l FROM lease WHERE id = 1 FOR SHARE;
  IF l.epoch <> expected THEN
    RAISE EXCEPTION USING ERRCODE = 'VF001',
      MESSAGE = format('fenced: this server held lease epoch %s, the database is at epoch %s (active: %s)',
                       expected, l.epoch, l.holder);
  END IF;
  IF l.expires_at <= clock_timestamp() THEN
    RAISE EXCEPTION USING ERRCODE = 'VF001',
      MESSAGE = format('fenced: lease epoch %s lapsed at %s without a renewal', expected, l.expires_at);
  END IF;
END;
$$;
