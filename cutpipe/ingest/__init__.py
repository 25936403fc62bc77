"""cutpipe.ingest."""
