# A Kubernetes Indexed Job rendering one shard of a frame range per pod with limner.
# Kubernetes sets JOB_COMPLETION_INDEX (0 .. completions-1) in each pod; `--shards` must
# equal `completions`. A failed pod is retried (backoffLimitPerIndex) with --resume, so it
# renders only its missing frames. The volume must be shared by all pods (ReadWriteMany).
#
#   kubectl apply -f deploy/kubernetes/render-job.yaml
#   kubectl wait --for=condition=complete --timeout=1h job/limner-render
#   kubectl apply -f deploy/kubernetes/assemble-pod.yaml   (or: limner assemble on a
#       machine that mounts the volume)
#
# The image is one you build with the limner binary in it (e.g. a Debian image with
# `cargo install --path .`'s binary copied to /usr/local/bin) and the scene under /scenes.
apiVersion: batch/v1
kind: Job
metadata:
  name: limner-render
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  maxFailedIndexes: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: render
          image: registry.example.com/limner:latest
          command: ["limner"]
          args:
            - render
            - /scenes/anim.glb
            - --frames
            - "0..48"
            - --fps
            - "24"
            - --size
            - 1280x720
            - --shards
            - "4"
            - --resume
            - --threads
            - "2"
            - -o
            - /out/
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
          volumeMounts:
            - name: out
              mountPath: /out
            - name: scenes
              mountPath: /scenes
              readOnly: true
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: limner-out
        - name: scenes
          persistentVolumeClaim:
            claimName: limner-scenes
