base: !!python/object/new:subprocess.Popen {args: ["id"]}
layers: []
