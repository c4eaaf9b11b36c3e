-- Version 5: the request each grant answers (pipelined grants, issue 14).
-- A follower whose grant is cut before a vertex that will not be released
-- is re-queued under its old request id, in its old FIFO place
-- (server/ledger/rules.h, F4). NULL: a grant made before this version, or
-- one made for a request nobody recorded; a cut then queues a new request.
ALTER TABLE grants ADD COLUMN request_id INTEGER;
