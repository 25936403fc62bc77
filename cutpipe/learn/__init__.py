"""cutpipe.learn."""
