"""Views of a program for people: the SVG of a ladder diagram and its live power flow."""
