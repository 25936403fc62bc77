"""cutpipe.viz."""
