from setuptools import find_packages, setup

package_name = 'whip_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description='MuJoCo plant of the 4-DOF arm swinging a 25-node whip, and its ROS 2 node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'plant_node = whip_sim:main',
        ],
    },
)
