# Verifies and assembles what deploy/kubernetes/render-job.yaml rendered: merges the
# manifests, re-renders a sample of frames and compares their hashes, writes the GIF.
#
#   kubectl apply -f deploy/kubernetes/assemble-pod.yaml
#   kubectl logs -f pod/limner-assemble        (ends with "verdict: OK (...)")
apiVersion: v1
kind: Pod
metadata:
  name: limner-assemble
spec:
  restartPolicy: Never
  containers:
    - name: assemble
      image: registry.example.com/limner:latest
      command: ["limner"]
      args: ["assemble", "/out", "--check", "-o", "/out/anim.gif"]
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
