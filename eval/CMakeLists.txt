# filled in by the eval work
