-- Version 4 (as migrations/0004_manager_state.sql): the parking manager's
-- state, so a restart (or a standby taking over) resumes it (issue 16).
-- Every change is written in the transaction of the audit row that records it.

-- The mission of each car that is on one or waits for one.
CREATE TABLE missions (
  car_id     TEXT PRIMARY KEY,    -- the car (cars.car_id)
  phase      TEXT NOT NULL CHECK (phase IN ('awaiting_space', 'to_charging', 'to_parking',
                                            'to_pickup', 'handed_over')),
  target     INTEGER,             -- the mission's target vertex; NULL while awaiting space
  pickup_id  BIGINT,              -- the pick-up request it serves (to_pickup, handed_over)
  pickup_car TEXT,                -- that request's named car; NULL: any ready car
  since_seq  BIGINT NOT NULL      -- audit.seq of the row written with it: the order cars wait in
);

-- Users waiting for a car at pick-up, first come first served.
CREATE TABLE pickup_queue (
  pickup_id BIGINT PRIMARY KEY,   -- as in the audit log (pickup=N); the queue's order
  car_id    TEXT                  -- the car asked for; NULL: any ready car
);

-- One row: the last pick-up id handed out, so ids never repeat after a restart.
CREATE TABLE manager_counters (
  id             INTEGER PRIMARY KEY CHECK (id = 1),
  last_pickup_id BIGINT NOT NULL
);
INSERT INTO manager_counters(id, last_pickup_id) VALUES (1, 0);
