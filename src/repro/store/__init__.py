"""Where results are kept: the content-addressed stage cache (entries, keys derived from the import
graph), atomic writes and the project's table files."""
