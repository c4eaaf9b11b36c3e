-- Version 5 (as migrations/0005_grant_request.sql): the request each grant
-- answers (pipelined grants, issue 14). NULL: a grant made before this
-- version, or one made for a request nobody recorded.
ALTER TABLE grants ADD COLUMN request_id BIGINT;
