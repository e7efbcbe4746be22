"""Generated model packages (one self-contained sub-package per spec). DO NOT EDIT: written by modelgen build.

Import a model as ``from generated import <name>``.
"""
