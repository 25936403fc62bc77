"""cutpipe.align."""
