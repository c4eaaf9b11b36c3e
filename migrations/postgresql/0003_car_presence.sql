-- Version 3 (as migrations/0003_car_presence.sql): what the ledger knows of
-- where a car's robot can be.
-- robot_id: the simulator robot the car's last hello named. NULL: not known yet.
ALTER TABLE cars ADD COLUMN robot_id INTEGER CHECK (robot_id IS NULL OR robot_id >= 0);
-- in_doubt: true while the car's position is in doubt (rules.h, "Position in
-- doubt"): its holds are quarantined and it may do nothing until it resyncs.
ALTER TABLE cars ADD COLUMN in_doubt BOOLEAN NOT NULL DEFAULT false;
