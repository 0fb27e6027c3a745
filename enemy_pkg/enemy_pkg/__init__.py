"""enemy_pkg: see the package description in package.xml."""
