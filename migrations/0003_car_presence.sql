-- Version 3: what the ledger knows of where a car's robot can be.
-- robot_id: the simulator robot the car's last hello named, so a restarted
-- server can still tell a car's own restart (same robot) from another
-- process claiming the car. NULL: not known yet (a car last seen before this
-- version); the next hello records it.
ALTER TABLE cars ADD COLUMN robot_id INTEGER CHECK (robot_id IS NULL OR robot_id >= 0);
-- in_doubt: 1 while the car's position is in doubt (rules.h, "Position in
-- doubt"): its holds are quarantined and it may do nothing until it resyncs.
ALTER TABLE cars ADD COLUMN in_doubt INTEGER NOT NULL DEFAULT 0 CHECK (in_doubt IN (0, 1));
