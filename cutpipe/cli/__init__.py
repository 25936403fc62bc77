"""cutpipe.cli."""
