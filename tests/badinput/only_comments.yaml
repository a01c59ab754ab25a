# a sweep file with nothing in it
