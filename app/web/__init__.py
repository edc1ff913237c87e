"""The viser demonstrator: the server, its tabs, the page and its panels."""
