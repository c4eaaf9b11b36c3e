-- Version 4: the parking manager's state, so a restart resumes it (issue 16).
-- Every change is written in the transaction of the audit row that records
-- it (a mission with its dispatch, dropoff_wait or handover row; a queued
-- pick-up with its pickup_request row, its removal with the dispatch that
-- serves it or its pickup_cancelled row).

-- The mission of each car that is on one or waits for one. Parked, charging
-- and charged cars have no row: where they stand says it.
CREATE TABLE missions (
  car_id     TEXT PRIMARY KEY,    -- the car (cars.car_id)
  phase      TEXT NOT NULL CHECK (phase IN ('awaiting_space', 'to_charging', 'to_parking',
                                            'to_pickup', 'handed_over')),
  target     INTEGER,             -- the mission's target vertex; NULL while awaiting space
  pickup_id  INTEGER,             -- the pick-up request it serves (to_pickup, handed_over)
  pickup_car TEXT,                -- that request's named car; NULL: any ready car
  since_seq  INTEGER NOT NULL     -- audit.seq of the row written with it: the order cars wait in
) WITHOUT ROWID;

-- Users waiting for a car at pick-up, first come first served.
CREATE TABLE pickup_queue (
  pickup_id INTEGER PRIMARY KEY,  -- as in the audit log (pickup=N); the queue's order
  car_id    TEXT                  -- the car asked for; NULL: any ready car
);

-- One row: the last pick-up id handed out, so ids never repeat after a restart.
CREATE TABLE manager_counters (
  id             INTEGER PRIMARY KEY CHECK (id = 1),
  last_pickup_id INTEGER NOT NULL
);
INSERT INTO manager_counters(id, last_pickup_id) VALUES (1, 0);
