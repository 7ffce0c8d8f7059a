"""volvis autograder: grades students' implementations against volvis_ref."""
