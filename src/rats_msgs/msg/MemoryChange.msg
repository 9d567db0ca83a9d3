# Published on /rats_core/memory/changes after every acknowledged write.
time stamp
string op               # "set" or "delete"
string path
string json             # the new value ("" for delete)
